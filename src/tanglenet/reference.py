r"""Every paper and literature value tanglenet uses, in one table, each with its source.

The code compares with these numbers (the ``reproduce`` report, the slow validation tests) or
draws them (guide lines and collapses in the figures); nothing else in the package writes one
as a literal.  Each entry is a :class:`Reference`: the value, its one-standard-deviation error
where the source gives one, what kind of number it is and where it comes from.

Kinds: ``paper`` - quoted by Kim, Wu & Han, *Percolation transition in entangled granular networks*,
Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3 (figure or equation named in ``source``);
``literature`` - an independent published value; ``exact`` - a closed form; ``measured`` - a
value measured with this package (large runs recorded in docs/), used as the expected value of
a slow test.

=====================  ==========  ===========================================================
key                    value       source
=====================  ==========  ===========================================================
paper.eta_c_ring       2.11        paper, Fig. 4b (S2/S1 crossing, non-periodic cubes)
paper.beta/gamma/      0.41, 1.80, paper, Figs. 4c-f (collapses with 3D percolation exponents)
paper.nu_bar           2.64
paper.tau              2.19        paper, Fig. 3g (n_s ~ s^-tau guide line)
paper.eta_c_eff        2.15        paper, Extended Data Fig. 7d (chi against |eta - eta_c^eff|)
paper.k_c_sphere/disk  2.74, 2.27  paper, Extended Data (thresholds of the sphere and disk models)
exact.vex_ring         pi/3        paper, Methods Eq. 7: v_ex = pi D^3 / 3
lit.beta ... omega     3D exponents Lorenz & Ziff 1998; Ballesteros et al. 1999
lit.eta_c_sphere       2.7351(2)   Lorenz & Ziff, J. Chem. Phys. 114, 3659 (2001)
lit.eta_c_disk         2.2653(5)   Yi & Tawerghi, PRE 79, 041134 (2009)
lit.C_k2_sphere        15/32       Dall & Christensen, PRE 66, 016121 (2002)
measured.*             ...         this package (docs/ensembles.md)
=====================  ==========  ===========================================================

The thin-disk threshold: the literature's 2.2653 (walled cubes, Yi & Tawerghi 2009) is 1.6 %
below what this package measures with both boundary conditions, 2.302 +- 0.003 (periodic
wrapping and walled spanning agree; an independent open-source code gets 2.3018 +- 0.0014 with
periodic windings); docs/ensembles.md discusses the difference.  The tests check the measured
value (:data:`DISK_ETA_C_MEASURED`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Reference", "REFERENCES", "PAPER_DOI", "value", "PAPER_EXPONENTS", "EXPONENTS_3D",
           "PAPER_ETA_C_RING", "PAPER_TAU", "PAPER_ETA_C_EFF", "THRESHOLDS", "RING_ETA_C_MEASURED",
           "DISK_ETA_C_MEASURED", "report_references"]

#: The paper every ``paper`` entry cites.
PAPER_DOI = "10.1038/s41467-025-66228-3"


@dataclass(frozen=True)
class Reference:
    """One reference value: ``value`` (and ``error``, one standard deviation, or None), its
    ``kind`` (paper, literature, exact, measured) and ``source`` (citation, figure or equation)."""

    value: float
    error: float | None
    kind: str
    source: str


_LZ98 = "Lorenz & Ziff, PRE 57, 230 (1998)"
_3D = "3D percolation (Stauffer & Aharony; Ballesteros et al. 1999)"
_NU = 0.876  # Ballesteros et al., J. Phys. A 32, 1 (1999)

#: The table: key -> :class:`Reference`.
REFERENCES: dict[str, Reference] = {
    # --- the paper (Kim, Wu & Han 2025) ---
    "paper.eta_c_ring": Reference(2.11, None, "paper", "paper, Fig. 4b (no independent literature value)"),
    "paper.beta": Reference(0.41, None, "paper", "paper, Figs. 4c-f (collapse exponent)"),
    "paper.gamma": Reference(1.80, None, "paper", "paper, Figs. 4d, f and Extended Data Fig. 7d"),
    "paper.nu_bar": Reference(2.64, None, "paper", "paper, Figs. 4c-f (nu_bar = 3 nu)"),
    "paper.tau": Reference(2.19, None, "paper", "paper, Fig. 3g (guide line s^-tau)"),
    "paper.eta_c_eff": Reference(2.15, None, "paper", "paper, Extended Data Fig. 7d (eta_c^eff)"),
    "paper.k_c_sphere": Reference(2.74, None, "paper", "paper, sphere CP threshold <k>_c"),
    "paper.k_c_disk": Reference(2.27, None, "paper", "paper, thin-disk CP threshold <k>_c"),
    "paper.min_mass_g": Reference(3.5, None, "paper", "paper, Methods: clusters lighter than 3.5 g are not weighed"),
    # --- exact ---
    "exact.vex_ring": Reference(math.pi / 3, 0.0, "exact", "exact: pi D^3/3 (paper, Methods, Eq. 7)"),
    # --- literature: 3D percolation exponents ---
    "lit.beta": Reference(0.418, None, "literature", _3D),
    "lit.gamma": Reference(1.793, None, "literature", _3D),
    "lit.nu": Reference(_NU, None, "literature", "Ballesteros et al., J. Phys. A 32, 1 (1999)"),
    "lit.nu_bar": Reference(3 * _NU, None, "literature", "3 nu, nu = 0.876 (Ballesteros et al. 1999)"),
    "lit.tau": Reference(2.189, None, "literature", _LZ98),
    "lit.omega": Reference(1.6, None, "literature", "correction-to-scaling exponent, " + _LZ98),
    "lit.Omega_s": Reference(0.64, 0.02, "literature",
                             "correction-to-scaling exponent of n_s ~ s^-tau (1 + b s^-Omega), " + _LZ98),
    # --- literature: thresholds (reduced density eta_c = n_c v_ex = <k>_c) ---
    "lit.eta_c_sphere": Reference(2.7351, 0.0002, "literature",
                                  "Lorenz & Ziff, J. Chem. Phys. 114, 3659 (2001): eta_c = 0.34189(2), <k>_c = 8 eta_c"),
    "lit.eta_c_disk": Reference(0.9614 * 6 / math.pi * math.pi ** 2 / 8, 0.0005 * 6 / math.pi * math.pi ** 2 / 8,
                                "literature",
                                "Yi & Tawerghi, PRE 79, 041134 (2009): pi n_c D^3/6 = 0.9614(5), eta_c = n_c pi^2 D^3/8"),
    "lit.C_k2_sphere": Reference(15 / 32, None, "literature",
                                 "Dall & Christensen, PRE 66, 016121 (2002): 3D RGG, C = 15/32"),
    "lit.collapse_quality": Reference(1.0, None, "literature",
                                      "Houdayer & Hartmann, PRB 70, 014418 (2004): S ~ 1 for a collapse within errors"),
    "lit.bimodality": Reference(5 / 9, None, "literature",
                                "SAS/STAT User's Guide (1990); Pfister et al., Front. Psychol. 4, 700 (2013)"),
    # --- measured with this package (docs/ensembles.md) ---
    "measured.eta_c_ring_periodic": Reference(2.1072, 0.0010, "measured",
                                              "tanglenet, periodic single-pass wrapping, N up to 1e7 (docs/ensembles.md)"),
    "measured.eta_c_disk": Reference(2.302, 0.003, "measured",
                                     "tanglenet, periodic wrapping and walled spanning, N up to 1e6 (docs/ensembles.md); "
                                     "an independent code: 2.3018(14) with periodic windings"),
}


def value(key: str) -> float:
    """The value of ``REFERENCES[key]`` (``KeyError`` naming the known keys if absent)."""
    try:
        return REFERENCES[key].value
    except KeyError:
        raise KeyError(f"no reference {key!r}; known: {', '.join(REFERENCES)}") from None


#: eta_c and exponents of the paper's collapses (Figs. 4c-f).
PAPER_EXPONENTS = {"beta": value("paper.beta"), "gamma": value("paper.gamma"), "nu_bar": value("paper.nu_bar")}
PAPER_ETA_C_RING = value("paper.eta_c_ring")
PAPER_TAU = value("paper.tau")
PAPER_ETA_C_EFF = value("paper.eta_c_eff")

#: 3D percolation exponents (literature).
EXPONENTS_3D = {k: value(f"lit.{k}") for k in ("beta", "gamma", "nu", "nu_bar", "tau", "omega")}

#: Published thresholds as reduced densities eta_c = n_c v_ex (= <k>_c), with sources.
THRESHOLDS = {
    "ring": {"eta_c": PAPER_ETA_C_RING, "source": "Kim, Wu & Han, Fig. 4b (non-periodic cubes, N <= 16000)"},
    "sphere": {"eta_c": value("lit.eta_c_sphere"), "eta_c_err": REFERENCES["lit.eta_c_sphere"].error,
               "source": REFERENCES["lit.eta_c_sphere"].source},
    "disk": {"eta_c": value("lit.eta_c_disk"), "eta_c_err": REFERENCES["lit.eta_c_disk"].error,
             "source": REFERENCES["lit.eta_c_disk"].source},
}

RING_ETA_C_MEASURED = REFERENCES["measured.eta_c_ring_periodic"]
DISK_ETA_C_MEASURED = REFERENCES["measured.eta_c_disk"]


def report_references() -> dict[str, tuple]:
    """The rows of the ``reproduce`` report's comparison: ``{quantity: (paper, literature, source)}``."""
    r = REFERENCES
    return {
        "vex_ring": (r["exact.vex_ring"].value, r["exact.vex_ring"].value, r["exact.vex_ring"].source),
        "eta_c_ring": (PAPER_ETA_C_RING, None, r["paper.eta_c_ring"].source),
        "k_c_sphere": (r["paper.k_c_sphere"].value, r["lit.eta_c_sphere"].value,
                       "Lorenz & Ziff, J. Chem. Phys. 114, 3659 (2001)"),
        "k_c_disk": (r["paper.k_c_disk"].value, r["lit.eta_c_disk"].value, "Yi & Tawerghi, PRE 79, 041134 (2009)"),
        "tau": (PAPER_TAU, r["lit.tau"].value, _LZ98),
        "beta": (r["paper.beta"].value, r["lit.beta"].value, _3D),
        "gamma": (r["paper.gamma"].value, r["lit.gamma"].value, _3D),
        "nu_bar": (r["paper.nu_bar"].value, r["lit.nu_bar"].value, r["lit.nu_bar"].source),
        "C_k2_sphere": (None, r["lit.C_k2_sphere"].value, r["lit.C_k2_sphere"].source),
    }
