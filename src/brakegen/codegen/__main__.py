"""``python -m brakegen.codegen --out DIR`` — derive, lower, emit and write the generated files.

``make regenerate`` runs it with ``--out generated`` from the project root (with the root on
PYTHONPATH so that ``derivations`` imports). ``--check`` writes nothing: it compares DIR with
what would be generated, prints a unified diff and exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import sys
import time

from brakegen.codegen import pipeline, write


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m brakegen.codegen", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (e.g. generated)")
    parser.add_argument("--templates", default=None, metavar="DIR", help="template folder (default: templates/ of the project)")
    parser.add_argument("--check", action="store_true", help="compare DIR with a fresh generation; write nothing")
    args = parser.parse_args(argv)

    t0 = time.perf_counter()
    generation = pipeline.generate(template_dir=args.templates)
    if args.check:
        diff = write.compare(generation.files, args.out)
        if diff:
            sys.stdout.write(diff)
            print(f"{args.out} is out of date: run `make regenerate`", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date ({len(generation.files)} files)")
        return 0
    write.write(generation.files, args.out)
    for k in generation.kernels:
        print(
            f"{k.name}: {k.ops_raw} operations as derived, {k.ops} after CSE "
            f"({len(k.temporaries)} temporaries)"
        )
    stages = ", ".join(f"{name} {s:.1f} s" for name, s in generation.seconds.items())
    print(f"wrote {len(generation.files)} files to {args.out} in {time.perf_counter() - t0:.1f} s ({stages})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
