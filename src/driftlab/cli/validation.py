"""``driftlab validate-model`` and ``driftlab fit-tire``."""

from __future__ import annotations

import json

from driftlab.cli.common import add_config_args, load_from_args
from driftlab.errors import DriftlabInputError, file_problem


def cmd_validate_model(args) -> int:
    from driftlab.experiments.validation import table3_markdown, validate_model
    from driftlab.results import check_out_dir

    cfg = load_from_args(args)
    out = args.out if args.out is not None else "runs/model-validation"
    check_out_dir(out, args.overwrite)
    metrics = validate_model(cfg, out, plots=not args.no_plots)
    print(table3_markdown(metrics))
    print(f"-> {out}")
    return 0


def cmd_fit_tire(args) -> int:
    import dataclasses

    from driftlab.plants.double_track import DoubleTrackParams, plant_tire_coefficients
    from driftlab.tires.fit import fit_simple_tire

    cfg = load_from_args(args)
    params = cfg.plant.params if isinstance(cfg.plant.params, DoubleTrackParams) else DoubleTrackParams()
    if args.tir_file:
        if (why := file_problem(args.tir_file)) is not None:
            raise DriftlabInputError(f"tir file {args.tir_file} {why}")
        params = dataclasses.replace(params, tir_file=args.tir_file)
    coeffs = plant_tire_coefficients(params)
    scaled = (params.tire_scale_ky, params.tire_scale_mu_y) != (1.0, 1.0)
    print(f"# tire {coeffs.source}: " + (f"the plant's scale factors applied: LKY x {params.tire_scale_ky:g}, "
                                          f"LMUY x {params.tire_scale_mu_y:g} ([plant] tire_scale_ky, tire_scale_mu_y)"
                                          if scaled else "no scale factors applied (LKY, LMUY as in the file)"))
    veh = cfg.vehicle
    rows = {}
    for axle, Fz in (("front", veh.Fz_f), ("rear", veh.Fz_r)):
        r = fit_simple_tire(coeffs, Fz, veh.mu)
        rows[axle] = r.__dict__
        print(f"# {axle:5s} axle Fz {Fz:7.0f} N: fitted B {r.B:8.3f} C {r.C:6.3f}, RMS error {r.rms:6.0f} N "
              f"({100 * r.rms_frac:.1f} % of mu Fz), max {r.max_err:6.0f} N; paper B {r.paper_B} C {r.paper_C}: "
              f"RMS {r.paper_rms:6.0f} N ({100 * r.paper_rms_frac:.1f} %)")
    print("# paste into a config to give the controller these tires (its belief):")
    print("[controller.tire]")
    print('kind = "mf"')  # eq. 2's B, C: so the block pastes into a config whose [tire] is another kind (fiala)
    for axle, suffix in (("front", "f"), ("rear", "r")):
        print(f"B_{suffix} = {rows[axle]['B']:.4f}")
        print(f"C_{suffix} = {rows[axle]['C']:.4f}")
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


def register(sub) -> None:
    p = sub.add_parser("validate-model", help="the paper's model validation (Table 3): 3-DoF model vs the double-track plant")
    p.add_argument("--out", help="result folder (default runs/model-validation)")
    p.add_argument("--overwrite", action="store_true", help="replace a result already in --out")
    p.add_argument("--no-plots", action="store_true", help="skip the figure")
    add_config_args(p)
    p.set_defaults(func=cmd_validate_model)

    p = sub.add_parser("fit-tire", help="fit the controller's simplified tire (B, C per axle) to a .tir file's lateral curve")
    p.add_argument("tir_file", nargs="?", help=".tir file (default: plant.tir_file, else the shipped one)")
    p.add_argument("--json", action="store_true", help="also print the full fit results as JSON")
    add_config_args(p)
    p.set_defaults(func=cmd_fit_tire)
