"""The `python -m bench.<part>` entry of a part that writes its own json and Markdown table
(bench/faults.py, bench/float_accuracy.py): --cases, the run, its files, the table."""
from __future__ import annotations

import argparse


def main(module, argv=None, **cases) -> int:
    """`module` has run(cases), save(res), table(res), RESULTS, TABLE and HERE; `cases`: the
    keywords of its --cases argument (choices= or type=, help=)."""
    name = module.__spec__.name if module.__spec__ is not None else module.__name__   # -m: not __main__
    ap = argparse.ArgumentParser(prog=f"python -m {name}", description=module.__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", **cases)
    a = ap.parse_args(argv)
    res = module.run(a.cases)
    module.save(res)
    print(module.table(res))
    print(f"wrote {module.RESULTS.relative_to(module.HERE.parent)}, {module.TABLE.relative_to(module.HERE.parent)}")
    return 0
