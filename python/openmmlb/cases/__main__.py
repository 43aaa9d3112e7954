"""python -m openmmlb.cases NAME [--diameter D] [--platform CPU] [--threads N] [--workers N | --scheduler ADDRESS]
                             [--out DIR] [--set key=value ...] [--list]"""

import argparse
import ast
import dataclasses
import sys

from . import CASES, parameters, run, series
from ._sweep import local_threads
from ._common import write_summary


def parse_value(field, text):
    kind = field.type if isinstance(field.type, type) else type(field.default)
    if kind is bool:
        return text.lower() in ("1", "true", "yes")
    if kind is tuple:
        values = [v for v in text.split(",") if v]
        try:
            return tuple(ast.literal_eval(v) for v in values)
        except (ValueError, SyntaxError):
            return tuple(values)
    return kind(text)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m openmmlb.cases", description=__import__("openmmlb.cases").cases.__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=sorted(CASES))
    parser.add_argument("--diameter", type=float, help="sphere diameter in lattice spacings (scales the case)")
    parser.add_argument("--platform", default="CPU")
    parser.add_argument("--threads", type=int)
    parser.add_argument("--workers", type=int, help="run a series' points on a local Dask cluster of N worker processes")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run a series' points on the running Dask cluster at ADDRESS")
    parser.add_argument("--out", help="output folder (default out/NAME)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="override a parameter")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--list", action="store_true", help="print the case's parameters (with --diameter and --set applied) and stop")
    args = parser.parse_args(argv)
    fields = {f.name: f for f in dataclasses.fields(CASES[args.name].Params)}
    overrides = {}
    for item in args.set:
        key, _, text = item.partition("=")
        if key not in fields:
            parser.error("--set %s: %s has no parameter %r (it has: %s)" % (item, args.name, key, ", ".join(fields)))
        overrides[key] = parse_value(fields[key], text)
    params = parameters(args.name, args.diameter, **overrides)
    if args.list:
        defaults = parameters(args.name)
        print("%s parameters (--set KEY=VALUE):" % args.name)
        for field in dataclasses.fields(params):
            value, default = getattr(params, field.name), getattr(defaults, field.name)
            changed = "" if value == default else "  (default %r)" % (default,)
            print("  %s = %r%s" % (field.name, value, changed))
        return
    if args.workers is not None or args.scheduler is not None:
        if args.name not in series():
            parser.error("%s is one run, not a series: --workers and --scheduler spread the points of a series (%s)"
                         % (args.name, ", ".join(series())))
        if args.workers is not None and args.scheduler is not None:
            parser.error("give --workers (a local cluster) or --scheduler (a running one), not both")
        if args.workers is not None:
            try:
                local_threads(args.workers, args.threads)
            except ValueError as error:
                parser.error(str(error))
    out = args.out or "out/%s" % args.name
    print("%s: %s" % (args.name, params), flush=True)
    summary = run(args.name, params, args.platform, args.threads, out, quiet=args.quiet, workers=args.workers,
                  scheduler=args.scheduler)
    sys.stdout.write(write_summary(out, summary))
    print("wrote", out)


if __name__ == "__main__":
    main()
