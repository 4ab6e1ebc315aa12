"""Benchmark: how long the derivation pipeline takes, against sympy's LagrangesMethod.

For each model, "ours" is the wall time of the whole pipeline from topology text
to numeric model: parse and validate (``load``/``loads``), derive the equations
with multipliers, eliminate the multipliers, form the symbolic second-order
matrices, state space and transfer matrix where small enough (``derive``), and
evaluate them (``numeric_model``). "LagrangesMethod" is the wall time for
sympy.physics.mechanics to build the Lagrangian of the same, already parsed
model and form its equations (``form_lagranges_equations``, constraints as
``hol_coneqs``, inputs and dissipation as forces). It does no elimination and
forms no state space or transfer matrix, and its time excludes parsing, so the
comparison is generous to it.

Each time is the best of 3 runs (1 with ``--quick``); sympy's cache is cleared
before every run, and every run parses and derives afresh. Models: the shipped
topologies in ``derive/*.toml``; a chain of n masses and springs; the same chain
with one extra coordinate ``z`` tied to x_n by the constraint ``z - x_n`` (the
input f acts on z, so the multiplier carries f and must be eliminated). The
name ``y`` is reserved by rfsea-gen, hence ``z``. The script is a measurement:
it reports whether the targets are met and always exits 0.
"""

import argparse
import sys
import time
from pathlib import Path

import sympy as sp
import sympy.physics.mechanics as me
from sympy.core.cache import clear_cache

from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.topology import load, loads

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_TARGET, CHAIN_TARGET, CHAIN_TARGET_N = 0.5, 10.0, 8


def chain_text(n, constrained=False):
    """Topology text of a chain of n masses, springs and dampers from ground."""
    par = [f'm{i} = {{ value = {1 + 0.1 * i:g}, unit = "kg" }}' for i in range(1, n + 1)]
    par += [f'k{i} = {{ value = {1000 * (1 + 0.05 * i):g}, unit = "N/m" }}' for i in range(1, n + 1)]
    par += [f'b{i} = {{ value = 2.0, unit = "N*s/m" }}' for i in range(1, n + 1)]
    xs = [f"x{i}" for i in range(1, n + 1)]
    coords = xs + ["z"] if constrained else xs

    def relative(i):  # spring/damper i connects x_{i-1} (ground for i = 1) to x_i
        return f"x{i}" if i == 1 else f"(x{i} - x{i - 1})"

    T = " + ".join(f"1/2*m{i}*diff(x{i})^2" for i in range(1, n + 1))
    V = " + ".join(f"1/2*k{i}*{relative(i)}^2" for i in range(1, n + 1))
    D = " + ".join(f"1/2*b{i}*diff({relative(i)})^2" for i in range(1, n + 1))
    lines = ["[topology]", f'name = "{"cchain" if constrained else "chain"}{n}"', "[parameters]",
             *par, "[coordinates]", *(f'{c} = {{ unit = "m" }}' for c in coords), "[energy]",
             f'kinetic = "{T}"', f'potential = "{V}"', f'dissipation = "{D}"']
    if constrained:
        lines += ["[constraints]", f'tie = "z - x{n}"']
    lines += ["[inputs]", f'f = {{ unit = "N", acts_on = "{"z" if constrained else f"x{n}"}" }}',
              'w = { unit = "N", acts_on = "x1", estimated = true }', "[model]",
              f"independent = [{', '.join(repr(x) for x in xs)}]".replace("'", '"'),
              'measured = ["x1"]']
    return "\n".join(lines) + "\n"


def lagranges_method(top):
    """Form the equations of the parsed topology with sympy.physics.mechanics."""
    t = me.dynamicsymbols._t
    qs = [me.dynamicsymbols(c.name) for c in top.coordinates]
    to_time = {}
    for c, q in zip(top.coordinates, qs):
        to_time.update({c.symbol: q, c.velocity: q.diff(t)})
    N = me.ReferenceFrame("N")
    forces = []
    for c, q in zip(top.coordinates, qs):
        point = me.Point(f"P_{c.name}")
        point.set_vel(N, q.diff(t) * N.x)
        generalised = sum((u.symbol * sp.diff(u.acts_on, c.symbol) for u in top.inputs), sp.S.Zero)
        dissipative = -sp.diff(top.dissipation, c.velocity)
        forces.append((point, (generalised + dissipative).xreplace(to_time) * N.x))
    lagrangian = (top.kinetic - top.potential).xreplace(to_time)
    constraints = [c.xreplace(to_time) for _, c in top.constraints]
    lm = me.LagrangesMethod(lagrangian, qs, forcelist=forces, frame=N,
                            hol_coneqs=constraints or None)
    return lm.form_lagranges_equations()


def best_of(repeats, fn):
    """Smallest wall time of ``repeats`` runs of ``fn`` (sympy cache cleared each time)."""
    times, result = [], None
    for _ in range(repeats):
        clear_cache()
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def measure(label, parse, repeats):
    ours, (d, model) = best_of(repeats, lambda: (lambda d: (d, numeric_model(d)))(derive(parse())))
    theirs, _ = best_of(repeats, lambda: lagranges_method(d.topology))
    row = (label, model.n_dof, ours, theirs, ours / theirs, d.A is not None,
           d.numerators is not None)
    print(f"{row[0]:<18} {row[1]:>5} {row[2]:>10.4f} {row[3]:>18.4f} {row[4]:>7.2f} "
          f"{'yes' if row[5] else 'no (numeric)':>13} {'yes' if row[6] else 'no (numeric)':>13}",
          flush=True)
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="chains up to n = 4, one run each")
    args = parser.parse_args(argv)
    repeats, sizes = (1, (1, 2, 4)) if args.quick else (3, (1, 2, 4, 8, 16))
    print(f"best of {repeats} run(s); ours = parse + derive + state space + transfer matrix "
          "+ numeric model;\nLagrangesMethod = form_lagranges_equations only (no parsing, no "
          "elimination, no state space,\nno transfer matrix), so the comparison is generous "
          "to it. symbolic A/G: formed symbolically,\nor 'no (numeric)' = left to numeric "
          "elimination in numeric_model.\n")
    print(f"{'model':<18} {'n_dof':>5} {'ours [s]':>10} {'LagrangesMethod [s]':>18} {'ratio':>7} "
          f"{'symbolic A':>13} {'symbolic G':>13}")
    rows = [measure(p.stem, lambda p=p: load(p), repeats) for p in sorted(ROOT.glob("derive/*.toml"))]
    shipped = list(rows)
    for constrained in (False, True):
        for n in sizes:
            text = chain_text(n, constrained)
            label = f"{'constr. chain' if constrained else 'chain'} n={n}"
            rows.append(measure(label, lambda text=text: loads(text), repeats))

    print()
    for label, _, ours, *_ in shipped:
        verdict = "target met" if ours < SHIPPED_TARGET else "target missed"
        print(f"{label}: {ours:.3f} s (target < {SHIPPED_TARGET} s): {verdict}")
    for row in rows[len(shipped):]:
        if row[0].endswith(f"n={CHAIN_TARGET_N}"):
            verdict = "target met" if row[2] < CHAIN_TARGET else "target missed"
            print(f"{row[0]}: {row[2]:.3f} s (target < {CHAIN_TARGET} s): {verdict}")
    if CHAIN_TARGET_N not in sizes:
        print(f"chain n={CHAIN_TARGET_N}: not run (--quick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
