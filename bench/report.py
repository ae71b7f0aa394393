"""The scaling study as a text table: measurements per N, growth exponents, where the Lagrangian
form overtakes VDC, and what the Pinocchio times include."""
from __future__ import annotations


def table(res: dict) -> str:
    lag = {r["n"]: r for r in res["lagrangian"]}
    hdr = (f"{'N':>3} {'gen s':>7} {'cc s':>7} {'ID Ir':>9} {'step Ir':>9} {'ID ns':>8} {'step ns':>9} "
           f"{'rnea ns':>8} | {'L gen s':>8} {'L cc s':>8} {'L Ir':>10} {'L ns':>9}")
    lines = [hdr, "-" * len(hdr)]

    def f(x, fmt):
        return format(x, fmt) if x is not None else "-"
    for r in res["vdc"]:
        L = lag.get(r["n"])
        if L and L.get("finished"):
            ltxt = (f"{L['codegen_s']:>8.2f} {L['c_compile_s']:>8.2f} {f(L['instructions'], '>10.0f')} "
                    f"{L['ns']:>9.0f}")
        elif L:
            ltxt = f"{'stopped: ' + L['stopped'][:60]}"
        else:
            ltxt = f"{'not run':>8}"
        lines.append(f"{r['n']:>3} {r['codegen_s']:>7.2f} {r['c_compile_s']:>7.2f} "
                     f"{f(r['inverse_dynamics_instructions'], '>9.0f')} {f(r['controller_step_instructions'], '>9.0f')} "
                     f"{r['inverse_dynamics_ns']:>8.0f} {r['controller_step_ns']:>9.0f} "
                     f"{r['pinocchio_rnea_python_ns']:>8.0f} | {ltxt}")
    lines.append("growth exponents (least squares on log-log):")
    for k, v in res["fits"].items():
        if v:
            lines.append(f"  {k:<44} N^{v['exponent']:.2f}   ({v['points']} points)")
    lines.append(f"Lagrangian form: largest N {res['lagrangian_largest_n']}; {res['lagrangian_stopped']}")
    for key, what in (("controller_step", "VDC controller step"), ("inverse_dynamics", "VDC inverse dynamics")):
        parts = []
        for kind in ("instructions", "time"):
            c = res["crossover"][f"{kind}_vs_{key}"]
            first = c["first_measured_n_lagrangian_slower"]
            fit = c["fitted_crossover_n"]
            parts.append(f"{kind}: " + (f"from N = {first}" if first else "not within the measured N")
                         + (f", fitted laws cross at N = {fit:.1f}" if fit else ""))
        lines.append(f"Lagrangian form costlier than the {what} - " + "; ".join(parts))
    lf = res.get("pinocchio_rnea_linear_fit")
    if lf:
        lines.append(f"pinocchio.rnea via Python, linear fit: {lf['intercept_ns']:.0f} ns + "
                     f"{lf['ns_per_dof']:.0f} ns/DOF (the intercept is mostly the binding's call cost)")
    lines.append("rnea is pinocchio.rnea through its Python binding (timeit; includes a call overhead, a no-op "
                 f"Python call is {res['python_noop_call_ns']:.0f} ns); C through a C loop; Ir = instructions per "
                 "call (callgrind).")
    return "\n".join(lines)
