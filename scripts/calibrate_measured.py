#!/usr/bin/env python
"""Calibrate a vehicle on the dynamometer runs of the project's shared data and predict held-out runs.

Development-time only: the measured runs are not shipped with the package and no test reads them.
Run from anywhere::

    .venv/bin/python scripts/calibrate_measured.py
    .venv/bin/python scripts/calibrate_measured.py --parameters a,b,c,mass,regen,aux   # B free as well
    .venv/bin/python scripts/calibrate_measured.py --base chevrolet_bolt_2017 --window 30

It reads the four runs in ``../shared/data/measured`` (relative to the repository root;
``--data`` to change): UDDS, HWFET, constant 65 km/h and constant 110 km/h of one anonymised
battery-electric car on a chassis dynamometer, 1 Hz, current positive on discharge (see that
folder's README for origin and licence). Then it

1. calibrates on all four runs and prints the report (fitted values, standard errors, per-run
   residual and energy error), with the measured and simulated battery energy split into the
   discharging and the charging (regeneration) part;
2. calibrates on UDDS + HWFET + 65 km/h and predicts the 110 km/h run;
3. does every leave-one-out combination: calibrate on three runs, predict the fourth;

a parameter the runs of a fit cannot determine (the fade speed without UDDS, the only run that
brakes to a stop often) is held at the base vehicle's value and the output says so;

and prints the energy error of each prediction (simulated minus measured battery terminal energy,
in % of the measured one), their mean absolute value and the worst. ``docs/calibration.md`` quotes
the output.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from tractive._checks import key_numbers
from tractive.cycles import read_measured_csv
from tractive.studies.calibrate import (DEFAULT_PARAMETERS, DEFAULT_WINDOW_S, UndeterminedParametersError, calibrate,
                                       evaluate_run, format_report, resolve_parameters, sample_power_w,
                                       standstill_power_w)
from tractive.cycles import load_cycle
from tractive.errors import InvalidInputError, TractiveError
from tractive.vehicle.presets import load_vehicle
from tractive.chain.simulate import simulate

REPO = Path(__file__).resolve().parent.parent
DEFAULT_DATA = REPO.parent / "shared" / "data" / "measured"
RUNS = {
    "udds": "bev_dyno_udds.csv",
    "hwfet": "bev_dyno_hwfet.csv",
    "const_65kmh": "bev_dyno_constant_65kmh.csv",
    "const_110kmh": "bev_dyno_constant_110kmh.csv",
}
# A mid-size battery-electric sedan of similar mass and pack voltage (96 cells in series) as the
# measured car, whose parameters are not published. Only its motor-efficiency map, transmission,
# limits and battery matter for the fit: road load, mass, regeneration share and auxiliary load are
# fitted.
DEFAULT_BASE = "tesla_model_3_rwd_2022"
OTHER_CYCLES = ("wltc_class3b", "us06", "japan_10_15_mode", "artemis_urban", "artemis_rural", "artemis_motorway_130",
                "la92", "nedc")
KWH = 3.6e6


def energy_split(vehicle, run) -> tuple[float, float, float, float]:
    """Measured and simulated battery energy while discharging and while charging [kWh]."""
    ts = simulate(vehicle, run.cycle).timeseries
    h = np.diff(run.time_s)
    sim = sample_power_w(ts["battery_power_w"].to_numpy()[1:], h)
    meas = run.battery_power_w

    def parts(p):
        return (np.trapezoid(np.maximum(p, 0.0), run.time_s) / KWH, np.trapezoid(np.minimum(p, 0.0), run.time_s) / KWH)

    return (*parts(meas), *parts(sim))


def braking_ratio(vehicle, run) -> tuple[int, float, float]:
    """Battery energy recovered in the run's decelerations against the wheel energy they release.

    A deceleration is 4 s or more of falling speed. The wheel energy is the simulated one of
    ``vehicle`` (its road load and mass): kinetic energy given up minus what the road load takes.
    The battery can get back at most the regeneration share times the drivetrain efficiency of
    it, so the ratio of the measured battery energy to it must be well below 1.
    Returns the number of decelerations, the wheel energy [kWh] and the ratio.
    """
    ts = simulate(vehicle, run.cycle).timeseries
    wheel = ts["wheel_power_w"].to_numpy()[1:] * np.diff(run.time_s)
    p = run.battery_power_w
    battery = 0.5 * (p[:-1] + p[1:]) * np.diff(run.time_s)
    falling = np.diff(run.speed_m_per_s) < -0.15
    events, w_sum, b_sum, i = 0, 0.0, 0.0, 0
    while i < falling.size:
        j = i
        while j < falling.size and falling[j]:
            j += 1
        if j - i >= 4:
            events += 1
            w_sum += wheel[i:j].sum()
            b_sum += battery[i:j].sum()
        i = max(j, i + 1)
    return events, w_sum / KWH, (b_sum / w_sum if w_sum < 0 else float("nan"))


def error_by_phase(vehicle, run, *, cruise_m_per_s2: float = 0.1, band_m_per_s=(20.0, 25.0)):
    """Where the energy error of a run sits: simulated minus measured battery energy per phase.

    Per step between samples, the measured and simulated battery energy (both trapezoidal over the
    values at the samples, as the fit integrates them), grouped by the step's speed change:
    cruising (below ``cruise_m_per_s2`` per second either way, moving), accelerating, braking, and
    standstill. Returns the errors of the phases in % of the run's measured energy, and the mean
    measured and simulated battery power [W] of the cruising steps whose mean speed is in
    ``band_m_per_s`` (with their number).
    """
    ts = simulate(vehicle, run.cycle).timeseries
    h = np.diff(run.time_s)
    sim = sample_power_w(ts["battery_power_w"].to_numpy()[1:], h)
    meas = run.battery_power_w
    e_sim = 0.5 * (sim[1:] + sim[:-1]) * h
    e_meas = 0.5 * (meas[1:] + meas[:-1]) * h
    v = run.speed_m_per_s
    vm = 0.5 * (v[1:] + v[:-1])
    dv = np.diff(v) / h
    moving = vm > 0.05
    phases = {"cruising": moving & (np.abs(dv) < cruise_m_per_s2), "accelerating": moving & (dv >= cruise_m_per_s2),
              "braking": moving & (dv <= -cruise_m_per_s2), "standstill": ~moving}
    total = e_meas.sum()
    errors = {k: 100.0 * (e_sim[m].sum() - e_meas[m].sum()) / total for k, m in phases.items()}
    band = phases["cruising"] & (vm >= band_m_per_s[0]) & (vm < band_m_per_s[1])
    n = int(band.sum())
    p_meas = float(e_meas[band].sum() / h[band].sum()) if n else float("nan")
    p_sim = float(e_sim[band].sum() / h[band].sum()) if n else float("nan")
    return errors, p_meas, p_sim, n


def braking_force_table(vehicle, run, *, band_n: float = 300.0, min_speed_m_per_s: float = 5.0):
    """Median battery regenerative force (-P/v) against the braking force the wheels need.

    Per 1 s step above ``min_speed_m_per_s`` whose needed braking force (inertial mass x
    deceleration minus the road load A + B v + C v^2 of ``vehicle``, which must have a
    ``[road_load]``) is positive, binned in bands of ``band_n``. Returns rows of (band low, band
    high, steps, median battery force, ratio of it to the band's middle). A battery force that
    levels off as the needed force grows is the mark of blended braking.
    """
    rl = vehicle.road_load
    v = run.speed_m_per_s
    vm = 0.5 * (v[1:] + v[:-1])
    decel = -np.diff(v) / np.diff(run.time_s)
    need = vehicle.body.inertial_mass_kg * decel - (rl.a_n + rl.b_n_per_m_per_s * vm + rl.c_n_per_m2_per_s2 * vm**2)
    p = run.battery_power_w
    force = -0.5 * (p[1:] + p[:-1]) / np.maximum(vm, 1e-9)
    rows = []
    for lo in np.arange(0.0, need.max(initial=0.0) + band_n, band_n):
        sel = (vm > min_speed_m_per_s) & (need >= lo) & (need < lo + band_n)
        if sel.sum() >= 3:
            med = float(np.median(force[sel]))
            rows.append((lo, lo + band_n, int(sel.sum()), med, med / (lo + 0.5 * band_n)))
    return rows


def calibrate_holding(runs, base, params, window_s: float, names, priors=None):
    """Calibrate; a parameter the runs cannot determine is held at the base's value, and said so.

    ``calibrate`` refuses a parameter that has no effect on the battery energy of the runs (at the
    base values or at the fitted ones) with an :class:`UndeterminedParametersError` that holds its
    key: a fold of the leave-one-out without UDDS, for example, has no braking to a stop and so
    cannot determine the fade speed. That parameter is taken out of the fitted ones (so held at the
    base vehicle's value) and the fit repeated; the report's notes say so, as ``tractive calibrate``
    reports the thermal parameters it holds. Any other refusal, or one that would leave nothing to
    fit, is raised.
    """
    keys = list(resolve_parameters(params))
    held: list[str] = []
    while True:
        try:
            cal = calibrate(runs, base, parameters=keys, window_s=window_s,
                            priors=None if priors is None else
                            {k: v for k, v in priors.items() if resolve_parameters([k])[0] in keys})
            break
        except UndeterminedParametersError as exc:
            dead = exc.parameters
            if set(dead) == set(keys):
                raise
            keys = [k for k in keys if k not in dead]
            held += dead
    if held:
        note = f"held at the base's values (the runs do not determine them): {', '.join(held)}"
        cal.report["notes"].append(note)
        print(f"  ({' + '.join(names)}: {note})")
    return cal


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="folder of the measured runs")
    parser.add_argument("--base", default=DEFAULT_BASE, help="base vehicle: preset name or vehicle TOML file")
    parser.add_argument("--parameters", default=",".join(DEFAULT_PARAMETERS),
                        help="parameters to fit, comma-separated keys or aliases (a, b, c, mass, efficiency, regen, regen_decel, fade, aux)")
    parser.add_argument("--window", type=float, default=DEFAULT_WINDOW_S, help="energy window of the residual [s]")
    parser.add_argument("--aux-from-standstill", action="store_true",
                        help="hold the auxiliary load at the mean standstill power of the calibration runs "
                             "(at least 0 W) instead of fitting it")
    parser.add_argument("--loss-model-motor", action="store_true",
                        help="replace the base's motor by a loss_model motor with the same limits (copper loss "
                             "0.05 W/(N m)^2 to start, no iron, windage or constant loss) and fit its copper loss too")
    parser.add_argument("--no-blending", action="store_true",
                        help="take the blending deceleration out of the base (the motor takes the regeneration "
                             "share of any braking; the presets set 0.9 m/s^2): with --parameters a,c,mass,regen,aux "
                             "the share-only regeneration model")
    parser.add_argument("--prior", action="append", default=[], metavar="KEY=SIGMA",
                        help="a prior on a fitted parameter around the base's value, SIGMA a fraction of it "
                             "(calibrate's priors; e.g. c=0.05); repeatable; given, they replace calibrate's default")
    parser.add_argument("--no-prior", action="store_true",
                        help="fit without any prior (calibrate's priors={}; the default is C within 5 %%)")
    parser.add_argument("--other-cycles", action="store_true",
                        help="also print the consumption of the car calibrated on all four runs on other built-in cycles")
    args = parser.parse_args(argv)
    try:
        priors = key_numbers(args.prior, "--prior", "c=0.05") or None
        if args.no_prior:
            if priors:
                raise InvalidInputError("--no-prior and --prior contradict each other; give one of them")
            priors = {}
    except InvalidInputError as exc:
        parser.error(str(exc))

    try:
        runs = {name: read_measured_csv(args.data / file, name=name) for name, file in RUNS.items()}
        base = load_vehicle(args.base)
        params = [p for p in args.parameters.split(",") if p.strip()]
        if args.no_blending:
            base = base.replace(**{"regen.max_deceleration_m_per_s2": None})
        if args.loss_model_motor:
            m = base.motor
            base = base.replace(motor={"type": "loss_model", "max_power_w": m.max_power_w,
                                       "max_torque_n_m": m.max_torque_n_m, "max_speed_rad_per_s": m.max_speed_rad_per_s,
                                       "copper_loss_w_per_n2_m2": 0.05})
            params.append("copper")
        if args.aux_from_standstill:
            params = [p for p in params if p.strip() not in ("aux", "auxiliary.power_w")]

        def fit(names):
            chosen = [runs[n] for n in names]
            start = base
            if args.aux_from_standstill:
                aux, seconds = standstill_power_w(chosen)
                if seconds > 0:
                    start = base.replace(**{"auxiliary.power_w": max(aux, 0.0)})
                print(f"  (auxiliary load held at {start.auxiliary.power_w:.1f} W: standstill power {aux:.1f} W "
                      f"over {seconds:.0f} s of {' + '.join(names)})")
            return calibrate_holding(chosen, start, params, args.window, names, priors=priors)

        print(f"base vehicle: {base.name} ({args.base}); window {args.window:g} s")
        print("\n== calibrated on all four runs")
        everything = fit(list(runs))
        print(format_report(everything.report))
        print("\n  battery energy [kWh]   measured: discharge  charge   fitted: discharge  charge   fitted/measured charge")
        for name, run in runs.items():
            md, mc, sd, sc = energy_split(everything.vehicle, run)
            ratio = f"{sc / mc:.2f}" if mc else "-"
            print(f"  {name:<21} {md:>19.4f} {mc:>7.4f} {sd:>17.4f} {sc:>7.4f}   {ratio:>8}")
        print("\n  decelerations (>= 4 s): battery energy measured / wheel energy of the fitted vehicle")
        for name, run in runs.items():
            n, w, ratio = braking_ratio(everything.vehicle, run)
            if n:
                print(f"  {name:<21} {n:>3} decelerations, wheel {w:+.4f} kWh, battery/wheel {ratio:.2f}")

        print("\n  braking force the wheels need (fitted road load and inertial mass) against the battery's")
        print("  regenerative force -P/v, per 1 s step above 5 m/s, medians:")
        for name in ("udds", "hwfet"):
            print(f"  {name}:  " + "; ".join(f"{lo:.0f}-{hi:.0f} N: {f:.0f} N ({r:.2f}, n={n})"
                                          for lo, hi, n, f, r in braking_force_table(everything.vehicle, runs[name])))

        print("\n  energy error of the fitted vehicle by phase, in % of the run's measured energy (cruising: speed "
              "change below 0.1 m/s per second),")
        print("  and the mean battery power of cruising at 20-25 m/s, measured against fitted:")
        for name, run in runs.items():
            errs, p_meas, p_sim, n = error_by_phase(everything.vehicle, run)
            cruise = f"{p_meas / 1e3:.1f} kW against {p_sim / 1e3:.1f} kW (n={n})" if n else "-"
            print(f"  {name:<14} " + " ".join(f"{k} {e:+.2f}" for k, e in errs.items()) + f";  20-25 m/s cruising {cruise}")

        print("\n== predictions of runs left out of the calibration (energy error: simulated - measured)")
        print(f"  {'calibrated on':<36} {'predicted run':<14} {'measured kWh':>12} {'predicted kWh':>13} {'error %':>8}"
              "   errors on the calibration runs %")
        splits = [("udds", "hwfet", "const_65kmh")] + [tuple(n for n in runs if n != held) for held in runs]
        errors = []
        fits = {}
        for i, train in enumerate(splits):
            held = [n for n in runs if n not in train]
            cal = fits[train] = fits.get(train) or fit(train)
            for h in held:
                ev = evaluate_run(cal.vehicle, runs[h], window_s=args.window)
                if i > 0:
                    errors.append(ev["energy_error_percent"])
                own = " ".join(f"{r['energy_error_percent']:+.2f}" for r in cal.report["runs"])
                print(f"  {' + '.join(train):<36} {h:<14} {ev['energy_measured_j'] / KWH:>12.4f} "
                      f"{ev['energy_simulated_j'] / KWH:>13.4f} {ev['energy_error_percent']:>+8.2f}   {own}")
            if i == 0:
                print("  -- leave one out:")
        err = np.abs(errors)
        print(f"\n  leave-one-out: mean |error| {err.mean():.2f} %, worst {err.max():.2f} % "
              "(goal: 2.5 % mean, 6 % worst)")
        if args.other_cycles:
            print("\n== the car calibrated on all four runs on other cycles (no measurements: a prediction)")
            print(f"  {'cycle':<22} {'Wh/km':>8} {'regen/wheel braking':>20}")
            for name in OTHER_CYCLES:
                s = simulate(everything.vehicle, load_cycle(name), on_limit="continue").summary
                recovered = s["regen_energy_j"] / -s["wheel_energy_negative_j"] if s["wheel_energy_negative_j"] else 0.0
                print(f"  {name:<22} {s['consumption_wh_per_km']:>8.1f} {recovered:>20.2f}")
    except TractiveError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
