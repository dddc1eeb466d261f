"""The white furnace (``marschner-wgpu bench furnace``): how much of the light a white fibre
intercepts does the model send out again, per incidence θ_i, lobe width β_R and
``longitudinal`` mode — for the float64 reference and, with ``--luts``, for baked GPU LUTs.

The measure ([SPEC] §3.1, ``../shared/MODEL-SPEC.md``): with L_o = S·E·cos θ_i, a fibre of
diameter D intercepts D·E·cos θ_i per unit length and sends out ∫ L_o D cos θ_r dω_r, so

    ρ(θ_i) = ∫_{−π/2}^{π/2} ∫_{−π}^{π} S(θ_i, θ_r, φ) cos²θ_r dφ dθ_r      (σ_a = 0).

A model that conserves energy gives ρ = the energy its lobes carry: here R + TT + TRT,
E₃(θ_d) = ½ ∫ Σ_{p ≤ 2} A(p, h) dh (:func:`lobe_energy`, at the specular θ_d = θ_i), which is
1 − (the p ≥ 3 share) less the loss of the Bravais split itself (Σ_p A_p < 1 once η' ≠ η'').
pbrt-v4's ``Hair.WhiteFurnace`` holds its model to [0.95, 1.05]; the project holds
``"energy_conserving"`` to within 5 % of E₃ for θ_i ≤ 60°, β_R 2.5°–12° and to ρ ≤ 1.05 up to
80° and 15° (α = 0: the tilt moves each lobe to another θ_d, where N's energy differs; the
table shows it). ``"paper"`` gives ρ ≈ 2: its M has area 2 over θ_r.

Quadrature: midpoints, ``FURNACE_THETA_R`` in θ_r and ``FURNACE_PHI`` over φ ∈ [0, π]
(N_p is even in φ: the half range, doubled). At 241 × 180 ρ is within 1e-3 of a 1441 × 1440
grid for the caustic TRT (the default) and within 1 % for the plain TRT, whose caustic is an
integrable singularity. The LUT furnace integrates S as the shader reads it
(:func:`marschner_wgpu.lut.sampling.lut_scattering_phi` or ``lut_scattering``, bilinear, the
exact cos θ_d) from the arrays ``Luts.to_numpy()`` returns.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from marschner_wgpu import lut
from marschner_wgpu.lut import sampling
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.vocabulary import LONGITUDINAL_MODES

__all__ = [
    "BAND_BETA_DEG",
    "BAND_THETA_DEG",
    "BAND_TOLERANCE",
    "FURNACE_PHI",
    "FURNACE_THETA_R",
    "RHO_MAX",
    "RHO_MAX_BETA_DEG",
    "RHO_MAX_THETA_DEG",
    "format_table",
    "furnace_grid",
    "furnace_rho",
    "furnace_rho_lut",
    "furnace_table",
    "lobe_energy",
    "run_bench_furnace",
    "white",
]

#: Midpoints in θ_r over [−π/2, π/2] (3.4 per standard deviation of the narrowest lobe of the
#: band, β_TT = 1.25°: √v = 2.5°).
FURNACE_THETA_R = 241
#: Midpoints in φ over [0, π].
FURNACE_PHI = 180
#: Midpoints in h over [−1, 1] for :func:`lobe_energy`.
LOBE_ENERGY_H = 4096
#: The band of the requirement: ρ within ``BAND_TOLERANCE`` of E₃ for these θ_i and β_R (°).
BAND_THETA_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
BAND_BETA_DEG = (2.5, 5.0, 7.5, 10.0, 12.0)
BAND_TOLERANCE = 0.05
#: No energy created: ρ ≤ ``RHO_MAX`` for θ_i and β_R up to these (°).
RHO_MAX = 1.05
RHO_MAX_THETA_DEG = (0.0, 20.0, 40.0, 60.0, 70.0, 80.0)
RHO_MAX_BETA_DEG = (2.5, 7.5, 12.0, 15.0)


def white(params: MarschnerParams | None = None, **changes: Any) -> MarschnerParams:
    """``params`` (default: the defaults) as a white fibre, σ_a = 0 (scalar), plus ``changes``."""
    base = params if params is not None else MarschnerParams()
    return base.replace(sigma_a=0.0, **changes)


def furnace_grid(n_theta: int = FURNACE_THETA_R, n_phi: int = FURNACE_PHI
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ_r (n_theta,), φ (n_phi,), weights (n_theta, n_phi)): midpoints, the weights holding
    cos²θ_r·Δθ_r·2Δφ (the doubled half range of φ)."""
    theta_r = (np.arange(n_theta) + 0.5) * (math.pi / n_theta) - 0.5 * math.pi
    phi = (np.arange(n_phi) + 0.5) * (math.pi / n_phi)
    w = (np.cos(theta_r) ** 2 * (math.pi / n_theta))[:, None] * np.full(n_phi, 2 * math.pi
                                                                         / n_phi)
    return theta_r, phi, w


def furnace_rho(params: MarschnerParams, theta_i: float | Sequence[float], *,
                n_theta: int = FURNACE_THETA_R, n_phi: int = FURNACE_PHI) -> np.ndarray:
    """ρ(θ_i) of ``reference.scattering`` (red channel; all equal for a white fibre), one per
    θ_i (radians)."""
    theta_r, phi, w = furnace_grid(n_theta, n_phi)
    out = []
    for ti in np.atleast_1d(np.asarray(theta_i, dtype=np.float64)):
        with np.errstate(under="ignore"):
            s = ref.scattering(ti, theta_r[:, None], phi[None, :], params)[..., 0]
        out.append(float(np.sum(s * w)))
    return np.array(out)


def furnace_rho_lut(arrays: Mapping[str, Any], theta_i: float | Sequence[float], *,
                    filter: str = "linear", n_theta: int = FURNACE_THETA_R,
                    n_phi: int = FURNACE_PHI) -> np.ndarray:
    """ρ(θ_i) of S read from LUT ``arrays`` (npz contract: ``lut.bake_numpy``,
    ``Luts.to_numpy``) as the shader reads it, one per θ_i (radians)."""
    theta_r, phi, w = furnace_grid(n_theta, n_phi)
    read = (sampling.lut_scattering_phi if lut.lut_n_axis(arrays) == "phi"
            else sampling.lut_scattering)
    out = []
    for ti in np.atleast_1d(np.asarray(theta_i, dtype=np.float64)):
        si = np.full((n_theta, n_phi), math.sin(ti))
        sr = np.broadcast_to(np.sin(theta_r)[:, None], si.shape)
        cp = np.broadcast_to(np.cos(phi)[None, :], si.shape)
        cd = ref.cos_theta_d_from_sines(si, sr)
        s = read(arrays, np.stack([si, sr, cp, cd], axis=-1), filter=filter)[..., 0]
        out.append(float(np.sum(s * w)))
    return np.array(out)


def lobe_energy(params: MarschnerParams, theta_d: float, n_h: int = LOBE_ENERGY_H
                ) -> tuple[float, float]:
    """(E₃, 1 − E_{p≥3}) at θ_d (radians) for ``params``' first colour channel.

    E₃ = ½ ∫ (A_0 + A_1 + A_2) dh, what R, TT and TRT carry (the invariant ∫ N_p dφ =
    ½ ∫ A_p dh of [SPEC] §5, for the plain lobes); E_{p≥3} = ½ ∫ A_2 F_in T/(1 − F_in T) dh,
    the geometric series of the higher orders (F_in = F(1/η', 1/η'', γ_t), T the
    transmittance). The two differ by 1 − Σ_p A_p, which is 0 at θ_d = 0 and ≈ 1 % at 60°.
    """
    h = (np.arange(n_h) + 0.5) * (2.0 / n_h) - 1.0
    cd = math.cos(theta_d)
    ep, epp = ref.bravais_indices(params.eta, cd)
    sigma = float(np.atleast_1d(np.asarray(params.sigma_a, dtype=np.float64))[0])
    sap = np.asarray(ref.sigma_a_prime(sigma, params.eta, cd))
    with np.errstate(under="ignore"):
        a = [ref.attenuation(p, h, ep, epp, sap, params.absorption) for p in range(3)]
        sin_gt = h / ep
        f_in = ref.fresnel(1.0 / ep, 1.0 / epp, ref.safe_asin(sin_gt))
        t = ref.transmittance(sap, ref.safe_sqrt(1.0 - sin_gt * sin_gt), params.absorption)
    ft = f_in * t
    rest = np.where(ft < 1.0, a[2] * ft / np.where(ft < 1.0, 1.0 - ft, 1.0), 0.0)
    return float(sum(np.mean(x) for x in a)), float(1.0 - np.mean(rest))


def furnace_table(thetas_deg: Sequence[float], betas_deg: Sequence[float],
                  modes: Sequence[str] = LONGITUDINAL_MODES,
                  alphas_deg: Sequence[float] = (0.0, -7.5), *, luts: bool = False,
                  lut_size: int = 256, base: MarschnerParams | None = None
                  ) -> list[dict[str, Any]]:
    """One row per (mode, α_R, β_R, θ_i): ``mode, alpha_r_deg, beta_r_deg, theta_i_deg, rho,
    rho_lut`` (None unless ``luts``: GPU bake ``bake_luts(...).to_numpy()``, ``lut_size``²),
    ``e3``, ``one_minus_p3``."""
    base = white(base)
    energy = {t: lobe_energy(base, math.radians(t)) for t in thetas_deg}
    th = np.radians(np.asarray(thetas_deg, dtype=np.float64))
    rows = []
    for mode in modes:
        for alpha in alphas_deg:
            for beta in betas_deg:
                p = base.replace(longitudinal=mode, alpha_r_deg=alpha, beta_r_deg=beta)
                rho = furnace_rho(p, th)
                rho_lut: list[float | None] = [None] * len(th)
                if luts:
                    from marschner_wgpu.bake import bake_luts

                    arrays = bake_luts(p, m_size=lut_size, n_size=lut_size).to_numpy()
                    rho_lut = list(furnace_rho_lut(arrays, th))
                for t, r, rl in zip(thetas_deg, rho, rho_lut, strict=True):
                    rows.append({"mode": mode, "alpha_r_deg": alpha, "beta_r_deg": beta,
                                 "theta_i_deg": t, "rho": float(r),
                                 "rho_lut": None if rl is None else float(rl),
                                 "e3": energy[t][0], "one_minus_p3": energy[t][1]})
    return rows


def format_table(rows: Sequence[dict[str, Any]], title: str = "") -> str:
    """Markdown: one table per (mode, α_R), θ_i down, β_R across; each cell ρ (reference) and,
    when baked, "/ ρ_LUT"; E₃ and 1 − E_{p≥3} beside θ_i."""
    out = [f"White furnace ρ(θ_i), σ_a = 0{title}", ""]
    groups: dict[tuple[str, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["mode"], r["alpha_r_deg"]), []).append(r)
    for (mode, alpha), rs in groups.items():
        betas = sorted({r["beta_r_deg"] for r in rs})
        thetas = sorted({r["theta_i_deg"] for r in rs})
        cell = {(r["theta_i_deg"], r["beta_r_deg"]): r for r in rs}
        lut_cols = any(r["rho_lut"] is not None for r in rs)
        what = "ρ ref / ρ LUT" if lut_cols else "ρ ref"
        out += [f"longitudinal = {mode!r}, α_R = {alpha:g}° ({what})", "",
                "| θ_i | E₃ | 1 − E_p≥3 | " + " | ".join(f"β_R {b:g}°" for b in betas) + " |",
                "|---:|---:|---:|" + "---:|" * len(betas)]
        for t in thetas:
            r0 = cell[(t, betas[0])]
            vals = []
            for b in betas:
                c = cell[(t, b)]
                vals.append(f"{c['rho']:.3f}" + (f" / {c['rho_lut']:.3f}"
                                                  if c["rho_lut"] is not None else ""))
            out.append(f"| {t:g}° | {r0['e3']:.3f} | {r0['one_minus_p3']:.3f} | "
                       + " | ".join(vals) + " |")
        out.append("")
    return "\n".join(out).rstrip()


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}"
                                         ) from None


def run_bench_furnace(argv: list[str]) -> int:
    """``marschner-wgpu bench furnace [--theta 0,20,...] [--beta 2.5,5,...] [--alpha 0,-7.5]
    [--modes energy_conserving,paper] [--luts] [--lut-size 256] [--json]``: print the table
    (or JSON rows)."""
    parser = argparse.ArgumentParser(prog="marschner-wgpu bench furnace",
                                     description="white-fibre furnace ρ(θ_i) per β_R and "
                                                 "longitudinal mode")
    parser.add_argument("--theta", type=_floats,
                        default=(0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0),
                        help="incidence angles θ_i in degrees (default 0,10,...,80)")
    parser.add_argument("--beta", type=_floats, default=(2.5, 5.0, 7.5, 10.0, 12.0, 15.0),
                        help="R lobe widths β_R in degrees (default 2.5,5,7.5,10,12,15)")
    parser.add_argument("--alpha", type=_floats, default=(0.0, -7.5),
                        help="R shifts α_R in degrees (default 0,-7.5: the band's and the "
                             "default)")
    parser.add_argument("--modes", default=",".join(LONGITUDINAL_MODES),
                        help="longitudinal modes, comma-separated")
    parser.add_argument("--luts", action="store_true",
                        help="also integrate S from GPU-baked LUTs (needs an adapter)")
    parser.add_argument("--lut-size", type=int, default=256, help="LUT size with --luts")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    modes = tuple(m.strip() for m in args.modes.split(",") if m.strip())
    bad = [m for m in modes if m not in LONGITUDINAL_MODES]
    if bad:
        parser.error(f"--modes: {bad[0]!r} is not one of {LONGITUDINAL_MODES}")
    rows = furnace_table(args.theta, args.beta, modes, args.alpha, luts=args.luts,
                         lut_size=args.lut_size)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    note = ""
    if args.luts:
        from marschner_wgpu import gpu

        note = f" (LUTs {args.lut_size}² rgba16float on {gpu.adapter_info()['name']})"
    print(format_table(rows, note))
    return 0


if __name__ == "__main__":  # python -m marschner_wgpu.bench.furnace
    import sys

    raise SystemExit(run_bench_furnace(sys.argv[1:]))
