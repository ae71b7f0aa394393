"""`zwidth`: the map of one spec and scenario, written as JSON and figures (docs/zwidth.md)."""
from __future__ import annotations

import sys
from pathlib import Path

from ..output_paths import atomic_write, check_file_path, claim_dir
from .case import load_case
from .plots import plot_plane, plot_radius
from .report import map_json_text
from .zwidth import PLANE_POINTS, ZWidthMap, k_grid, zwidth_map

MARKER = "outputs.json"
OUTPUTS = ("zwidth.json", "spectral_radius.png", "plane.png")


def zwidth(spec_path, scenario=None, out_dir=None, k_range=None, points=None, json_file=None,
           plane_k=None, plane_points: int = PLANE_POINTS, force: bool = False,
           progress=lambda msg: print(msg, file=sys.stderr)) -> ZWidthMap:
    """Linearise the loop of `spec_path` with `scenario` (name, path or None: the spec's default)
    over the k grid, and write zwidth.json, spectral_radius.png and plane.png into `out_dir`
    (and the JSON to `json_file` as well). Bad input raises SpecError before any work."""
    if json_file is not None:
        check_file_path(json_file, "the JSON file")
    case = load_case(spec_path, scenario)
    if case.hold is None:
        raise case.scenario.error("surface", "gives no pressing equilibrium: the scenario needs a surface and a "
                                  "path segment that ends below it", "a contact scenario such as impedance-2")
    out = Path(out_dir) if out_dir is not None else Path("build") / "zwidth" / case.name
    claim_dir(out, MARKER, OUTPUTS, force)
    ks = k_grid(*(k_range or k_grid()[[0, -1]]), points or len(k_grid()))
    m = zwidth_map(case, ks, plane_k, plane_points, progress)
    text = map_json_text(m)
    atomic_write(out / "zwidth.json", text)
    if json_file is not None:
        atomic_write(json_file, text, "the JSON file")
    plot_radius(m, out / "spectral_radius.png")
    if m.plane is not None:
        plot_plane(m, out / "plane.png")
    return m
