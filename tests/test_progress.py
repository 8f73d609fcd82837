"""Progress output: tqdm bars on a terminal, clean newline-terminated lines elsewhere (a log file)."""

import io

from tanglenet.progress import progress_bar


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_lines_without_carriage_returns_when_not_a_terminal():
    buf = io.StringIO()
    bar = progress_bar(total=40, desc="sweep", unit="trial", initial=10, stream=buf, delay=0.0, interval=0.0)
    for _ in range(30):
        bar.update(1)
    bar.set_postfix_str("3 steps/s")
    bar.close()
    text = buf.getvalue()
    assert "\r" not in text and text.endswith("\n")
    assert text.splitlines()[0].startswith("sweep:  28% 11/40 trial")
    assert text.splitlines()[-1].startswith("sweep: 100% 40/40 trial") and "3 steps/s" in text.splitlines()[-1]


def test_unknown_total_and_unit_scale_in_line_mode():
    buf = io.StringIO()
    bar = progress_bar(total=None, desc="settle", unit="tau", unit_scale=0.5, stream=buf, delay=0.0, interval=0.0)
    bar.update(3)
    bar.close()
    assert buf.getvalue().splitlines()[-1].startswith("settle: 1.5 tau [")


def test_a_terminal_gets_a_tqdm_bar_and_disabled_is_silent():
    tty = _Tty()
    bar = progress_bar(total=5, desc="x", stream=tty, delay=0.0)
    assert type(bar).__module__.startswith("tqdm")
    bar.update(5)
    bar.close()
    assert "\r" in tty.getvalue()
    quiet = io.StringIO()
    bar = progress_bar(total=5, desc="x", stream=quiet, enabled=False, delay=0.0, interval=0.0)
    bar.update(5)
    bar.close()
    assert quiet.getvalue() == ""
