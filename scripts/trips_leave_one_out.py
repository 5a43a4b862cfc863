#!/usr/bin/env python
"""Leave-one-out over the shared road trips, as issue 11's check runs it.

Development-time only (the trips are not shipped and no test reads them)::

    PYTHONPATH=src .venv/bin/python scripts/trips_leave_one_out.py
    PYTHONPATH=src .venv/bin/python scripts/trips_leave_one_out.py --hold road_load.c_n_per_m2_per_s2
    PYTHONPATH=src .venv/bin/python scripts/trips_leave_one_out.py --set cabin.solar_load_w=500
    PYTHONPATH=src .venv/bin/python scripts/trips_leave_one_out.py --no-prior
    PYTHONPATH=src .venv/bin/python scripts/trips_leave_one_out.py --also road_load.b_n_per_m_per_s

For each trip: ``calibrate`` on the other trips with the base preset and every default (what
``tractive calibrate --measured ... --base bmw_i3_60ah_2014`` does), then ``simulate`` the trip from
time, speed, altitude and ambient temperature only with ``on_limit='continue'`` (what ``tractive
simulate --vehicle fitted.toml --cycle TRIP.csv --on-limit continue`` does), and print the error of
the trip's battery energy. ``--hold KEY`` leaves a default parameter out of the fit (held at the
base's value), ``--also KEY`` fits one more, ``--window S`` sets calibrate's energy window and ``--set KEY=VALUE`` changes the base (given the thermal tables it lacks at their
defaults first), ``--prior KEY=SIGMA`` replaces calibrate's default prior (C within 5 % of the base's
value; ``tractive calibrate --prior``) and ``--no-prior`` fits without any:
what-ifs, not the judged command.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from tractive._checks import key_numbers
from tractive.chain.simulate import simulate
from tractive.cycles.csv import read_cycle_csv, read_measured_csv
from tractive.studies.calibrate import (DEFAULT_PARAMETERS, DEFAULT_THERMAL_PARAMETERS, DEFAULT_WINDOW_S, calibrate,
                                       resolve_parameters)
from tractive.errors import InvalidInputError, TractiveError
from tractive.vehicle.params import with_thermal_defaults
from tractive.vehicle.presets import load_vehicle

REPO = Path(__file__).resolve().parent.parent
DEFAULT_TRIPS = REPO.parent / "shared" / "data" / "real_driving"
J_PER_KWH = 3.6e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trips", type=Path, default=DEFAULT_TRIPS, help="folder of the trips (default: %(default)s)")
    parser.add_argument("--base", default="bmw_i3_60ah_2014", help="base preset or vehicle file")
    parser.add_argument("--hold", action="append", default=[], metavar="KEY",
                        help="a default parameter to leave out of the fit (repeatable)")
    parser.add_argument("--set", dest="settings", action="append", default=[], metavar="KEY=VALUE",
                        help="a value of the base vehicle (a number; repeatable)")
    parser.add_argument("--prior", action="append", default=[], metavar="KEY=SIGMA",
                        help="a prior around the base's value, SIGMA a fraction of it (repeatable; given, "
                             "they replace calibrate's default)")
    parser.add_argument("--also", action="append", default=[], metavar="KEY",
                        help="a parameter to fit besides the defaults (repeatable)")
    parser.add_argument("--window", type=float, default=DEFAULT_WINDOW_S, metavar="S",
                        help="calibrate's energy window [s] (default: %(default)s)")
    parser.add_argument("--no-prior", action="store_true",
                        help="fit without any prior (the default is calibrate's: C within 5 %%)")
    args = parser.parse_args(argv)
    try:
        return leave_one_out(args)
    except TractiveError as exc:  # bad input: one line, status 2
        parser.error(str(exc))


def leave_one_out(args) -> int:
    """Print each trip's error, then the seasons' mean |error| and the worst."""
    priors = key_numbers(args.prior, "--prior", "c=0.05") or None
    if args.no_prior:
        if priors:
            raise InvalidInputError("--no-prior and --prior contradict each other; give one of them")
        priors = {}
    paths = sorted(args.trips.glob("*.csv"))
    if not paths:
        raise InvalidInputError(f"no trips (*.csv) in {args.trips}")
    base = load_vehicle(args.base)
    if args.settings:
        changes = key_numbers(args.settings, "--set", "cabin.solar_load_w=500")
        base = with_thermal_defaults(base)[0].replace(**changes)
    parameters = None
    if args.hold or args.also:
        every = (*DEFAULT_PARAMETERS, *DEFAULT_THERMAL_PARAMETERS)
        unknown = sorted(set(args.hold) - set(every))
        if unknown:
            raise InvalidInputError(f"--hold {', '.join(unknown)}: not a default parameter; allowed: {', '.join(every)}")
        also = [k for k in resolve_parameters(args.also) if k not in every] if args.also else []
        parameters = [key for key in every if key not in args.hold] + also
    runs = {p.stem: read_measured_csv(p) for p in paths}
    errors = {}
    for path in paths:
        others = [runs[name] for name in runs if name != path.stem]
        fitted = calibrate(others, base, parameters=parameters, thermal=True if parameters else None,
                           priors=priors, window_s=args.window).vehicle
        result = simulate(fitted, read_cycle_csv(path), on_limit="continue")
        predicted = result.summary["battery_terminal_energy_j"]
        errors[path.stem] = 100.0 * (predicted / runs[path.stem].energy_j - 1.0)
        print(f"{path.stem}: {errors[path.stem]:+.1f} %", flush=True)
    for season, key in (("summer", "tripa"), ("winter", "tripb")):
        values = [abs(e) for name, e in errors.items() if key in name]
        if values:
            print(f"{season}: mean |error| {np.mean(values):.1f} % over {len(values)} trips")
    print(f"worst |error| {max(abs(e) for e in errors.values()):.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
