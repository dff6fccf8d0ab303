"""The `tether-fmu` command.

    tether-fmu sweep SPEC.toml --out DIR [--scheduler ADDRESS] [--workers N] [--serial]
    tether-fmu scene NAME --out FILE.csv [--duration S] [--step S] [--set NAME=VALUE ...]
    tether-fmu locate
"""

import argparse
import sys


def _value(text):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="tether-fmu", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    sw = sub.add_parser("sweep", help="run a sweep specification (TOML) on Dask or serially")
    sw.add_argument("spec")
    sw.add_argument("--out", required=True, help="directory for results.parquet, summary.png")
    sw.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    sw.add_argument("--workers", type=int, default=2,
                    help="worker processes of the LocalCluster (default 2)")
    sw.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    sw.add_argument("--quiet", action="store_true", help="no progress lines")
    sc = sub.add_parser("scene", help="run one scene and write its table as CSV")
    sc.add_argument("name")
    sc.add_argument("--out", required=True)
    sc.add_argument("--duration", type=float)
    sc.add_argument("--step", type=float)
    sc.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a scene setting, FMU parameter or held input (repeatable)")
    sub.add_parser("locate", help="print the Tether.fmu in use")
    args = ap.parse_args(argv)

    if args.command == "locate":
        from .fmu import locate
        print(locate())
        return 0
    if args.command == "sweep":
        from . import sweep
        spec = sweep.load_spec(args.spec)
        results = sweep.run(spec, scheduler=args.scheduler, workers=args.workers,
                            serial=args.serial, progress=not args.quiet)
        for p in sweep.write(results, args.out, spec):
            print(f"wrote {p}")
        counts = results["status"].value_counts().to_dict()
        print("cases: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
        return 0
    from .scenes import scene
    from .sweep import classify, _model_variables
    sc_ = scene(args.name)
    variables = {v.name: v for v in _model_variables(None)}
    kw = {"parameters": {}, "inputs": {}}
    for item in args.set:
        name, _, text = item.partition("=")
        kind = classify(name, sc_, variables)
        if kind is None:
            ap.error(f"{name} is neither a setting of {args.name} nor an FMU parameter or input")
        if kind == "setting":
            kw[name] = _value(text)
        else:
            kw[kind + "s"][name] = _value(text)
    for k in ("duration", "step"):
        if getattr(args, k) is not None:
            kw[k] = getattr(args, k)
    table = sc_.function(progress=True, **kw)
    table.to_csv(args.out, index=False)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
