"""Small topologies the tests share (not a test module: nothing here is collected)."""

from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.topology import loads

__all__ = ["ONE_MASS", "TWO_INPUTS", "PRODUCT", "ROTARY", "HOSTILE", "HOSTILE_DESCRIPTION",
           "HOSTILE_PARAMETER", "HOSTILE_ASSUMPTION", "HOSTILE_ERRATUM", "small",
           "HOSTILE_NAMES", "NEAR_MISS_NAMES", "hostile_name", "rename_names", "dense"]

# No known input: a mass on a spring, only pushed from outside (estimated F_e).
ONE_MASS = '''
[topology]
name = "onemass"
description = "a mass on a spring, pushed from outside only"

[parameters]
M_1 = { value = 2.0, unit = "kg", description = "mass" }
B_1 = { value = 20.0, unit = "N*s/m", description = "damping" }
K_1 = { value = 5000.0, unit = "N/m", description = "stiffness" }

[coordinates]
x_p = { unit = "m", description = "position" }

[energy]
kinetic = "1/2*M_1*diff(x_p)^2"
potential = "1/2*K_1*x_p^2"
dissipation = "1/2*B_1*diff(x_p)^2"

[inputs]
F_e = { unit = "N", acts_on = "x_p", estimated = true, description = "external force" }

[model]
independent = ["x_p"]
measured = ["x_p"]

[observer]
sample_time = 1e-3

[observer.q_filter]
order = 2
cutoff_hz = 25.0

[observer.sensors.x_p]
range = 0.01
bits = 16

[observer.noise.random_walk]
F_e = 1.0e3
'''

# Two known inputs on a two-mass chain: F_1 pushes the actuator mass, F_2 pulls
# it (acts on -x_a), F_e pushes the load; the independent coordinates are not in
# the measured order.
TWO_INPUTS = '''
[topology]
name = "twoinputs"
description = "two masses and a spring, two actuators on the first mass"

[parameters]
M_a = { value = 400.0, unit = "kg", description = "actuator mass" }
B_a = { value = 3700.0, unit = "N*s/m", description = "actuator damping" }
M_b = { value = 22.0, unit = "kg", description = "load mass" }
B_b = { value = 200.0, unit = "N*s/m", description = "load damping" }
K_s = { value = 141350.0, unit = "N/m", description = "spring stiffness" }

[coordinates]
x_b = { unit = "m", description = "load position" }
x_a = { unit = "m", description = "actuator position" }

[energy]
kinetic = "1/2*M_a*diff(x_a)^2 + 1/2*M_b*diff(x_b)^2"
potential = "1/2*K_s*(x_b - x_a)^2"
dissipation = "1/2*B_a*diff(x_a)^2 + 1/2*B_b*diff(x_b)^2"

[inputs]
F_1 = { unit = "N", acts_on = "x_a", description = "first actuator" }
F_2 = { unit = "N", acts_on = "-x_a", description = "second actuator" }
F_e = { unit = "N", acts_on = "x_b", estimated = true, description = "external force" }

[model]
independent = ["x_b", "x_a"]
measured = ["x_a", "x_b"]

[observer]
sample_time = 1e-3

[observer.q_filter]
order = 2
cutoff_hz = 25.0

[observer.sensors.x_a]
range = 0.01
bits = 16

[observer.sensors.x_b]
range = 0.01
bits = 16

[observer.noise.random_walk]
F_e = 1.0e3

[observer.noise.input]
F_1 = 1.0e-4
F_2 = 1.0e-4
'''


def small(text):
    """``(model, designs)`` of a topology text."""
    top = loads(text)
    m = numeric_model(derive(top))
    return m, design(top, m)


# A mass whose inertia is a product of two parameters, pushed by a known force.
PRODUCT = """
[topology]
name = "product"
[parameters]
m = { value = 2.0, unit = "kg" }
r = { value = 1.5, unit = "1" }
kz = { value = 1000.0, unit = "N/m", fixed = true }
b = { value = 3.0, unit = "N*s/m" }
[coordinates]
z = { unit = "m" }
[energy]
kinetic = "1/2*m*r*diff(z)^2"
potential = "1/2*kz*z^2"
dissipation = "1/2*b*diff(z)^2"
[inputs]
f = { unit = "N", acts_on = "z" }
[model]
independent = ["z"]
measured = ["z"]
"""

# A rotary joint: torques in N m, angles in rad (nothing of the paper's N and m).
ROTARY = """
[topology]
name = "rotary_joint"
description = "Rotary SEA: motor, gearbox and torsion spring driving a link"

[parameters]
J_m = { value = 2.0e-5, unit = "kg*m^2", description = "rotor inertia" }
B_m = { value = 1.0e-4, unit = "N*m*s/rad", description = "rotor friction" }
J_l = { value = 0.05, unit = "kg*m^2", description = "link inertia" }
B_l = { value = 0.2, unit = "N*m*s/rad", description = "link friction" }
K_t = { value = 300.0, unit = "N*m/rad", description = "torsion spring" }
N = { value = 50.0, unit = "1", description = "gear ratio", fixed = true }

[coordinates]
theta_m = { unit = "rad", description = "motor angle" }
theta_l = { unit = "rad", description = "link angle" }

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_l*diff(theta_l)^2"
potential = "1/2*K_t*(theta_m/N - theta_l)^2"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2"

[inputs]
tau_m = { unit = "N*m", acts_on = "theta_m", description = "motor torque" }
tau_ext = { unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque" }

[model]
independent = ["theta_m", "theta_l"]
measured = ["theta_m", "theta_l"]

[observer]
sample_time = 5e-4

[observer.sensors.theta_m]
range = 6.283185307179586
counts = 4096

[observer.sensors.theta_l]
range = 6.283185307179586
bits = 14

[observer.noise.random_walk]
tau_ext = 10.0
"""


# Text a topology file may carry, made to break out of the page it is printed into.
HOSTILE_DESCRIPTION = "# not a heading <script>alert(1)</script> | [link](javascript:alert(1))"
HOSTILE_PARAMETER = "<img src=x onerror=alert(1)> a | b ![i](http://127.0.0.1:9/i.png) *em*"
HOSTILE_ASSUMPTION = "<a href=\"javascript:alert(1)\">click</a> `code` <http://127.0.0.1:9/>"
HOSTILE_ERRATUM = ("\\href{javascript:alert(1)}{x} \\[\\frac{1}{2}\\] | cell\n"
                   "# heading\n<iframe src=\"http://127.0.0.1:9/\"></iframe> [r]: javascript:x")

#: ONE_MASS with the hostile texts, and a reference that disagrees (no damping)
#: so its erratum is printed.
HOSTILE = (ONE_MASS
           .replace('description = "a mass on a spring, pushed from outside only"',
                    f"description = '{HOSTILE_DESCRIPTION}'\n"
                    f"assumptions = ['{HOSTILE_ASSUMPTION}']")
           .replace('description = "mass"', f"description = '{HOSTILE_PARAMETER}'")
           + f"""
[references.hostile]
kind = "equation"
printed = "F_e = M_1*diff(x_p,2) + K_1*x_p"
erratum = '''{HOSTILE_ERRATUM}'''
""")


def dense(coordinates, terms):
    """A chain of ``coordinates`` masses with fully coupled mass, damping and
    stiffness matrices, each entry a sum of ``terms`` parameters (drawn in turn
    from a pool of 20 per matrix); a known force on the first mass, an estimated
    one on the last, every coordinate measured. Small as a file, but its
    symbolic inverse and transfer matrix are very large."""
    names = [f"q_{i}" for i in range(coordinates)]
    pools = {"m": ("kg", 1.0), "c": ("N*s/m", 20.0), "k": ("N/m", 5000.0)}
    lines = ["[topology]", f'name = "dense{coordinates}x{terms}"', "", "[parameters]"]
    lines += [f'{p}_{k} = {{ value = {value}, unit = "{unit}" }}'
              for p, (unit, value) in pools.items() for k in range(20)]
    lines += ["", "[coordinates]"] + [f'{q} = {{ unit = "m" }}' for q in names]
    pairs = [(i, j) for i in range(coordinates) for j in range(i, coordinates)]

    def form(pool, of):
        out = []
        for e, (i, j) in enumerate(pairs):
            entry = " + ".join(f"{pool}_{(e * terms + t) % 20}" for t in range(terms))
            # a heavy diagonal keeps the matrices positive definite at the values
            weight = f"{4 * coordinates}*" if i == j else ""
            twice = "" if i == j else "2*"
            out.append(f"{twice}{weight}({entry})*{of(names[i])}*{of(names[j])}")
        return "1/2*(" + " + ".join(out) + ")"

    lines += ["", "[energy]", f'kinetic = "{form("m", lambda q: f"diff({q})")}"',
              f'potential = "{form("k", lambda q: q)}"',
              f'dissipation = "{form("c", lambda q: f"diff({q})")}"',
              "", "[inputs]", f'F_u = {{ unit = "N", acts_on = "{names[0]}" }}',
              f'F_e = {{ unit = "N", acts_on = "{names[-1]}", estimated = true }}',
              "", "[model]", f"independent = {names}".replace("'", '"'),
              f"measured = {names}".replace("'", '"'),
              "", "[observer]", "sample_time = 1e-3"]
    for q in names:
        lines += [f"[observer.sensors.{q}]", "step = 1e-6"]
    lines += ["[observer.noise.random_walk]", "F_e = 1.0e3",
              "[observer.noise.input]", "F_u = 1.0e-4"]
    return "\n".join(lines) + "\n"


#: A one-line erratum with every kind of markup a free text can hold (never a
#: backslash, so no TeX: the multi-line, TeX-quoting HOSTILE_ERRATUM is refused).
HOSTILE_LINE_ERRATUM = ("<script>alert(1)</script> | cell # heading <iframe "
                        "src=\"http://127.0.0.1:9/\"></iframe> [r]: javascript:x "
                        "[l](javascript:alert(1)) $x^2$ www.example.org a@b.example "
                        "&lt;b&gt; _em_ ~~gone~~ <http://127.0.0.1:9/>")
#: HOSTILE with that erratum: a file that loads, every free text hostile.
HOSTILE_ONE_LINE = HOSTILE.replace(HOSTILE_ERRATUM, HOSTILE_LINE_ERRATUM)
__all__ += ["HOSTILE_LINE_ERRATUM", "HOSTILE_ONE_LINE"]


#: Names that break generated code unless refused, by class. ``{name}`` and
#: ``{NAME}`` stand for the topology's name, ``{coord}`` and ``{COORD}`` for one
#: of its measured coordinates (see :func:`hostile_name`).
HOSTILE_NAMES = {
    "C and C++ keywords": [  # C89, C99, C11, C23, C++98 to C++23, TS, GNU
        "auto", "register", "volatile", "goto", "restrict", "inline", "typeof",
        "typeof_unqual", "alignas", "alignof", "bool", "constexpr", "nullptr",
        "static_assert", "thread_local", "asm", "class", "template", "typename", "virtual",
        "mutable", "explicit", "friend", "namespace", "operator", "wchar_t", "char16_t",
        "char32_t", "decltype", "noexcept", "concept", "requires", "co_await", "co_return",
        "co_yield", "char8_t", "consteval", "constinit", "export", "import", "module",
        "final", "override", "xor", "bitand", "compl", "not_eq", "reflexpr", "synchronized",
        "fortran", "main"],
    "C library and platform macros": [
        "NAN", "INFINITY", "HUGE_VAL", "HUGE_VALF", "EDOM", "ERANGE", "EILSEQ", "EINVAL",
        "I", "complex", "imaginary", "CMPLX", "int32_t", "uint8_t", "int_fast16_t",
        "size_t", "INT32_MAX", "SIZE_MAX", "true", "false", "NULL", "errno", "offsetof",
        "sinf", "fabsf", "sqrtl", "isnan", "signbit", "M_PI", "M_E", "FLT_EPSILON",
        "DBL_MAX", "CHAR_BIT", "EOF", "stdout", "EXIT_FAILURE", "printf", "memcpy",
        "FE_INEXACT", "noreturn", "linux", "unix", "i386", "sun", "mips", "WIN32"],
    "template identifiers": [
        "ref", "AD", "BD", "C", "L", "EFO_H", "EFO_G", "IMP_A", "LOOP_D", "C_LOAD", "TS",
        "STATES", "INPUTS", "MEASURED", "LIMITS", "KF_BOUND", "STATUS_MEASUREMENT",
        "STATUS_INPUT", "STATUS_INVALID", "KalmanFilter", "ExternalForceObserver",
        "Controller", "estimate", "estimate_k", "np", "self", "kf", "efo", "ctl", "y", "u",
        "d", "v", "tau", "logs", "inputs", "measured", "any", "float", "int", "len",
        "max", "range", "ValueError", "match", "case", "type", "None", "lambda"],
    "names built on the topology's name": [
        "{name}_real", "{name}_kf_t", "{name}_kf_init", "{name}_kf_update",
        "{name}_kf_predict", "{name}_kf_step", "{name}_efo_step", "{name}_ctl_step",
        "{name}_ctl_t", "{NAME}_REAL", "{NAME}_TS", "{NAME}_LIT", "{NAME}_FINITE",
        "{NAME}_N_STATES", "{NAME}_STATUS_INPUT", "{NAME}_CTL_OPEN", "{NAME}_OBSERVER_H",
        "{NAME}_X_{COORD}", "{name}_X_{coord}", "{NAME}_LIMIT_{COORD}", "{name}_REAL",
        "{NAME}_kf_step"],
    "case collisions after derivation": [
        "{coord}_DOT", "{coord}_Dot", "{COORD}_DDOT", "{COORD}", "{coord}_dot"],
    "reserved underscores": ["a__b", "x__y_z", "_x", "x_", "__x"],
}

#: Names close to those above that are not reserved: accepted, and the
#: generated code built with them compiles and runs. No two differ only in case.
NEAR_MISS_NAMES = [
    "Nan", "Ref", "kf2", "ctl_gain", "linux2", "Edom", "sinf2", "Complex", "i", "n", "w",
    "o", "f", "mode", "statuses", "M_g", "x0", "err0", "Tau", "value", "limit", "order",
    "rows", "{name}_x", "{name}_gain", "{name}_real2", "{NAME}_TS2", "{coord}_d0t", "Ctl",
    "concepts", "requires2", "Float", "Self", "Kf", "estimate2", "M_PI2", "Int32_t"]


def hostile_name(pattern, topology, coordinate):
    """A name of :data:`HOSTILE_NAMES` or :data:`NEAR_MISS_NAMES` for a topology."""
    return pattern.format(name=topology, NAME=topology.upper(), coord=coordinate,
                          COORD=coordinate.upper())


def rename_names(text, mapping):
    """A topology text with declared names (whole words) replaced at once by
    ``mapping``, everywhere but in errata (free text, some near their length limit)."""
    import re
    pattern = re.compile(r"\b(" + "|".join(map(re.escape, mapping)) + r")\b")
    return "".join(line if line.startswith("erratum") else
                   pattern.sub(lambda m: mapping[m.group()], line)
                   for line in text.splitlines(keepends=True))


# A ball-screw SEA written twice: in SI, and with every unit it can take in
# another scale (g, cm, mm, deg, turn, kN, mN*m). Values and sensors are the
# same quantities, so the two must give the same model and observers.
_SCREW = '''
[topology]
name = "screw"
description = "ball-screw SEA, spring between the nut and the load"

[parameters]
J_m = {{ value = {J_m}, description = "rotor inertia" }}
B_m = {{ value = {B_m}, description = "rotor friction" }}
M_l = {{ value = {M_l}, description = "load mass" }}
B_l = {{ value = {B_l}, description = "load friction" }}
K_s = {{ value = {K_s}, description = "spring stiffness" }}
B_s = {{ value = 20.0, unit = "N*s/m", description = "spring damping" }}
N_m = {{ value = {N_m}, description = "screw reduction", fixed = true }}

[coordinates]
theta_m = {{ unit = "{angle}", description = "motor angle" }}
x_l = {{ unit = "{length}", description = "load position" }}
x_s = {{ unit = "{length}", description = "spring deflection" }}

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*M_l*diff(x_l)^2"
potential = "1/2*K_s*x_s^2"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(x_l)^2 + 1/2*B_s*diff(x_s)^2"

[constraints]
spring = "x_s - x_l + theta_m/N_m"

[inputs]
tau_m = {{ unit = "{torque}", acts_on = "theta_m", description = "motor torque" }}
F_ext = {{ unit = "{force}", acts_on = "x_l", estimated = true, description = "external force" }}

[model]
independent = ["theta_m", "x_l"]
measured = ["theta_m", "x_s"]

[observer]
sample_time = 1e-3

[observer.sensors.theta_m]
{theta_sensor}
counts = 20000

[observer.sensors.x_s]
range = {x_range}
bits = 13
limit = {x_limit}

[observer.noise.random_walk]
F_ext = {walk}

[observer.noise.input]
tau_m = {torque_noise}
'''

_SCREW_UNITS = {
    "si": dict(J_m='0.64e-5, unit = "kg*m^2"', B_m='0.6e-4, unit = "N*m*s/rad"',
               M_l='22.0, unit = "kg"', B_l='200.0, unit = "N*s/m"',
               K_s='141350.0, unit = "N/m"', N_m='7854.0, unit = "rad/m"',
               angle="rad", length="m", torque="N*m", force="N",
               theta_sensor="range = 6.283185307179586", x_range="0.01", x_limit="0.05",
               walk="1.0e3", torque_noise="1.0e-8"),
    "scaled": dict(J_m='64.0, unit = "g*cm^2"', B_m='0.06, unit = "mN*m*s/rad"',
                   M_l='22000.0, unit = "g"', B_l='0.2, unit = "N*s/mm"',
                   K_s='141.35, unit = "kN/m"', N_m='7.854, unit = "rad/mm"',
                   angle="deg", length="mm", torque="mN*m", force="kN",
                   theta_sensor='unit = "turn"\nrange = 1.0', x_range="10.0", x_limit="50.0",
                   walk="1.0e-3", torque_noise="1.0e-2"),
}


def screw(units="si"):
    """The ball-screw SEA in SI (``"si"``) or in other scales (``"scaled"``:
    g*cm^2, g, N*s/mm, kN/m, rad/mm, deg, mm, mN*m, kN, a sensor in turns)."""
    return _SCREW.format(**_SCREW_UNITS[units])


__all__ += ["screw"]


#: The rotary joint's impedance targets in its own units (kg*m^2, N*m*s/rad, N*m/rad).
ROTARY_UNITS = ("kg*m^2", "N*m*s/rad", "N*m/rad")


def control_table(impedances, units=ROTARY_UNITS, extra=""):
    """A ``[control]`` table: ``impedances`` maps a mode name to its (mass,
    damping, stiffness), each written with its unit of ``units``; ``extra`` is
    TOML added under ``[control]`` (bandwidth, source) before the modes."""
    text = "\n[control]\n" + extra + "\n"
    for name, values in impedances.items():
        text += f"\n[control.impedance.{name}]\n"
        for key, value, unit in zip(("mass", "damping", "stiffness"), values, units):
            text += f'{key} = {{ value = {value!r}, unit = "{unit}" }}\n'
    return text


def rotary_controlled(impedances, units=ROTARY_UNITS, extra=""):
    """The rotary joint with a ``[control]`` table (:func:`control_table`)."""
    return ROTARY + control_table(impedances, units, extra)
__all__ += ["ROTARY_UNITS", "control_table", "rotary_controlled"]
