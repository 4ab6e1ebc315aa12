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


# A rotary SEA with its spring deflection as a (dependent) coordinate, measured by
# a motor encoder and either the deflection's encoder or a torque sensor on the
# spring, K_t*(theta_m/N - theta_l): an [outputs] entry.
_ROTARY_SENSED = '''
[topology]
name = "rotary_sensed"
description = "Rotary SEA: motor, gearbox, torsion spring with a torque sensor, link"

[parameters]
J_m = {{ value = 2.0e-5, unit = "kg*m^2", description = "rotor inertia" }}
B_m = {{ value = 1.0e-4, unit = "N*m*s/rad", description = "rotor friction" }}
J_l = {{ value = 0.05, unit = "kg*m^2", description = "link inertia" }}
B_l = {{ value = 0.2, unit = "N*m*s/rad", description = "link friction" }}
K_t = {{ value = 300.0, unit = "N*m/rad", description = "torsion spring" }}
B_t = {{ value = 0.05, unit = "N*m*s/rad", description = "torsion spring damping" }}
N = {{ value = 50.0, unit = "1", description = "gear ratio", fixed = true }}

[coordinates]
theta_m = {{ unit = "rad", description = "motor angle" }}
theta_l = {{ unit = "rad", description = "link angle" }}
phi = {{ unit = "rad", description = "spring deflection" }}

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_l*diff(theta_l)^2"
potential = "1/2*K_t*phi^2"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2 + 1/2*B_t*diff(phi)^2"

[constraints]
spring = "phi - theta_m/N + theta_l"

[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m", description = "motor torque" }}
tau_ext = {{ unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque" }}

[outputs]
{outputs}

[model]
independent = ["theta_m", "theta_l"]
measured = ["theta_m", "{second}"]

[observer]
sample_time = 5e-4

[observer.sensors.theta_m]
range = 6.283185307179586
counts = 4096

[observer.sensors.{second}]
{sensor}

[observer.noise.random_walk]
tau_ext = 10.0
'''

#: The deflection encoder's step (rad): the torque sensor's is K_t times it.
ROTARY_SENSED_STEP = 1e-5
#: The torque sensor on the spring, in N*m.
ROTARY_TORQUE_OUTPUT = ('tau_s = { value = "K_t*(theta_m/N - theta_l)", unit = "N*m", '
                        'description = "torque sensor on the spring" }')


def rotary_sensed(second="tau_s", outputs=ROTARY_TORQUE_OUTPUT, sensor=None):
    """The rotary SEA with a deflection coordinate ``phi``, measured at ``theta_m``
    and ``second`` (``phi``, or an ``[outputs]`` entry of ``outputs``: by default
    the torque sensor ``tau_s = K_t*(theta_m/N - theta_l)`` with step
    ``K_t * ROTARY_SENSED_STEP``); ``sensor`` is the second sensor's table body."""
    if sensor is None:
        step = ROTARY_SENSED_STEP * (1.0 if second == "phi" else 300.0)
        sensor = f"step = {step!r}"
    return _ROTARY_SENSED.format(outputs=outputs, second=second, sensor=sensor)


__all__ += ["ROTARY_SENSED_STEP", "ROTARY_TORQUE_OUTPUT", "rotary_sensed"]


# A rotary SEA whose output flange (a small inertia) sits on a stiff torsion bar
# to the link: its mode is at 2270 Hz, the firmware runs at 1 kHz, and only the
# motor and the flange have encoders.
FLANGE = """
[topology]
name = "flange_joint"
description = "Rotary SEA whose output flange sits on a stiff torsion bar to the link"

[parameters]
J_m = { value = 2.0e-5, unit = "kg*m^2", description = "rotor inertia" }
B_m = { value = 1.0e-4, unit = "N*m*s/rad", description = "rotor friction" }
N = { value = 50.0, unit = "1", description = "gear ratio", fixed = true }
K_t = { value = 300.0, unit = "N*m/rad", description = "series torsion spring" }
J_f = { value = 1.0e-4, unit = "kg*m^2", description = "flange inertia" }
B_f = { value = 0.05, unit = "N*m*s/rad", description = "flange friction" }
K_b = { value = 2.0e4, unit = "N*m/rad", description = "stiff torsion bar, flange to link" }
J_l = { value = 0.05, unit = "kg*m^2", description = "link inertia" }
B_l = { value = 0.2, unit = "N*m*s/rad", description = "link friction" }

[coordinates]
theta_m = { unit = "rad", description = "motor angle" }
theta_f = { unit = "rad", description = "flange angle" }
theta_l = { unit = "rad", description = "link angle" }

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_f*diff(theta_f)^2 + 1/2*J_l*diff(theta_l)^2"
potential = "1/2*K_t*(theta_m/N - theta_f)^2 + 1/2*K_b*(theta_f - theta_l)^2"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_f*diff(theta_f)^2 + 1/2*B_l*diff(theta_l)^2"

[inputs]
tau_m = { unit = "N*m", acts_on = "theta_m", description = "motor torque" }
tau_ext = { unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque" }

[model]
independent = ["theta_m", "theta_f", "theta_l"]
measured = ["theta_m", "theta_f"]

[observer]
sample_time = 1e-3

[observer.sensors.theta_m]
range = 6.283185307179586
counts = 4096

[observer.sensors.theta_f]
range = 6.283185307179586
bits = 16

[observer.noise.random_walk]
tau_ext = 10.0

[observer.noise.input]
tau_m = 1.0e-8
"""

# A rotary SEA whose compliant gearbox has an output with no inertia (theta_g is
# left out of the kinetic energy): the gearbox spring K_g and the series spring
# K_t are in series, K_g K_t/(K_g + K_t) = 200 N m/rad, and
# theta_g = (2/3) theta_m/N + (1/3) theta_l. MASSLESS_GEAR_CONDENSED is that
# condensation written by hand.
_MASSLESS_GEAR = """
[topology]
name = "massless_gear"
description = "Rotary SEA with a compliant gearbox whose output has no inertia"

[parameters]
J_m = {{ value = 2.0e-5, unit = "kg*m^2", description = "rotor inertia" }}
B_m = {{ value = 1.0e-4, unit = "N*m*s/rad", description = "rotor friction" }}
N = {{ value = 50.0, unit = "1", description = "gear ratio", fixed = true }}
J_l = {{ value = 0.05, unit = "kg*m^2", description = "link inertia" }}
B_l = {{ value = 0.2, unit = "N*m*s/rad", description = "link friction" }}
{springs}

[coordinates]
theta_m = {{ unit = "rad", description = "motor angle" }}
{gear}theta_l = {{ unit = "rad", description = "link angle" }}

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_l*diff(theta_l)^2{gear_kinetic}"
potential = "{potential}"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2{gear_damping}"

[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m", description = "motor torque" }}
tau_ext = {{ unit = "N*m", acts_on = "{ext_on}", estimated = true, description = "external torque" }}

[model]
independent = [{independent}]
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


def massless_gear(gear_kinetic="", gear_damping="", ext_on="theta_l", gear_spring=True):
    """The rotary SEA with a massless gearbox output ``theta_g`` (see above);
    ``gear_kinetic``/``gear_damping`` add terms to its energies, ``ext_on``
    moves the external torque, ``gear_spring=False`` leaves ``theta_g`` held by
    nothing (the gearbox spring dropped)."""
    springs = ('K_g = { value = 600.0, unit = "N*m/rad", description = "gearbox stiffness" }\n'
               'K_t = { value = 300.0, unit = "N*m/rad", description = "series spring" }')
    potential = ("1/2*K_g*(theta_m/N - theta_g)^2 + 1/2*K_t*(theta_g - theta_l)^2"
                 if gear_spring else "1/2*K_t*(theta_m/N - theta_l)^2")
    return _MASSLESS_GEAR.format(
        springs=springs, potential=potential, ext_on=ext_on,
        gear='theta_g = { unit = "rad", description = "gearbox output (no inertia)" }\n',
        gear_kinetic=gear_kinetic, gear_damping=gear_damping,
        independent='"theta_m", "theta_g", "theta_l"')


MASSLESS_GEAR = massless_gear()
MASSLESS_GEAR_CONDENSED = _MASSLESS_GEAR.format(
    springs='K_e = { value = 200.0, unit = "N*m/rad", description = "K_g, K_t in series" }',
    potential="1/2*K_e*(theta_m/N - theta_l)^2", ext_on="theta_l", gear="",
    gear_kinetic="", gear_damping="", independent='"theta_m", "theta_l"')

# Two masses on a spring k_s (and a damper c_s) between them, the first driven by
# f_u, the second pushed by the estimated F_e; ``ground`` adds a spring (and a
# damper) from the first to the ground. Without it the fast mode's eigenvalue
# has modulus exactly
# sqrt(k_s (1/m_1 + 1/m_2)) (with any damping c_s below critical).
_TWO_MASS = """
[topology]
name = "two_mass"
[parameters]
m_1 = {{ value = {m_1!r}, unit = "kg" }}
m_2 = {{ value = {m_2!r}, unit = "kg" }}
k_s = {{ value = {k!r}, unit = "N/m" }}
c_s = {{ value = {c!r}, unit = "N*s/m" }}
k_0 = {{ value = {ground!r}, unit = "N/m" }}
c_0 = {{ value = 1.0, unit = "N*s/m" }}
[coordinates]
x_1 = {{ unit = "m" }}
x_2 = {{ unit = "m" }}
[energy]
kinetic = "1/2*m_1*diff(x_1)^2 + 1/2*m_2*diff(x_2)^2"
potential = "1/2*k_s*(x_2 - x_1)^2{ground_term}"
dissipation = "1/2*c_s*(diff(x_2) - diff(x_1))^2{ground_damping}"
[inputs]
f_u = {{ unit = "N", acts_on = "x_1" }}
F_e = {{ unit = "N", acts_on = "x_2", estimated = true }}
[model]
independent = ["x_1", "x_2"]
measured = ["x_1", "x_2"]
[observer]
sample_time = {sample_time!r}
{extra}
[observer.sensors.x_1]
step = 1e-6
[observer.sensors.x_2]
step = 1e-6
[observer.noise.random_walk]
F_e = 1.0
[observer.noise.input]
f_u = 1.0e-6
"""


def two_mass(m_1=1.0, m_2=0.01, k=1.0e5, c=1.0, ground=0.0, sample_time=1e-3, extra=""):
    """The two-mass chain above; ``extra`` is TOML added to ``[observer]``."""
    return _TWO_MASS.format(m_1=m_1, m_2=m_2, k=k, c=c, ground=float(ground or 1.0),
                            ground_term=" + 1/2*k_0*x_1^2" if ground else "",
                            ground_damping=" + 1/2*c_0*diff(x_1)^2" if ground else "",
                            sample_time=sample_time, extra=extra)


__all__ += ["FLANGE", "MASSLESS_GEAR", "MASSLESS_GEAR_CONDENSED", "massless_gear", "two_mass"]


# A three-mass chain: motor, gearbox output and link, two torsion springs; the
# second spring's deflection d_2 is a coordinate (a torque sensor on it).
_THREE_MASS = '''
[topology]
name = "three_mass"
description = "motor, gearbox output and link on two torsion springs"

[parameters]
J_m = {{ value = 2.0e-5, unit = "kg*m^2", description = "rotor inertia" }}
B_m = {{ value = 1.0e-4, unit = "N*m*s/rad", description = "rotor friction" }}
J_g = {{ value = 1.0e-3, unit = "kg*m^2", description = "gearbox output inertia" }}
B_g = {{ value = 1.0e-3, unit = "N*m*s/rad", description = "gearbox friction" }}
J_l = {{ value = 0.05, unit = "kg*m^2", description = "link inertia" }}
B_l = {{ value = 0.2, unit = "N*m*s/rad", description = "link friction" }}
K_1 = {{ value = 2000.0, unit = "N*m/rad", description = "gearbox stiffness" }}
K_2 = {{ value = 300.0, unit = "N*m/rad", description = "torsion spring" }}
N = {{ value = 50.0, unit = "1", description = "gear ratio", fixed = true }}

[coordinates]
theta_m = {{ unit = "rad", description = "motor angle" }}
theta_g = {{ unit = "rad", description = "gearbox output angle" }}
theta_l = {{ unit = "rad", description = "link angle" }}
d_2 = {{ unit = "rad", description = "torsion spring deflection" }}

[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*J_g*diff(theta_g)^2 + 1/2*J_l*diff(theta_l)^2"
potential = "1/2*K_1*(theta_m/N - theta_g)^2 + 1/2*K_2*d_2^2"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_g*diff(theta_g)^2 + 1/2*B_l*diff(theta_l)^2"

[constraints]
spring = "d_2 - theta_g + theta_l"

[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m", description = "motor torque" }}
tau_ext = {{ unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque" }}

[model]
independent = ["theta_m", "theta_g", "theta_l"]
measured = [{measured}]

[observer]
sample_time = 5e-4

{sensors}
[observer.noise.random_walk]
tau_ext = 10.0

[observer.noise.input]
tau_m = 1.0e-6
'''

_THREE_MASS_SENSORS = {
    "theta_m": "range = 6.283185307179586\ncounts = 4096",
    "theta_g": "range = 6.283185307179586\nbits = 14",
    "theta_l": "range = 6.283185307179586\nbits = 14",
    "d_2": "range = 0.05\nbits = 14",
}


def three_mass(measured=("theta_m", "d_2")):
    """The three-mass chain measured at ``measured`` (coordinates among theta_m,
    theta_g, theta_l and the second spring's deflection d_2)."""
    sensors = "".join(f"[observer.sensors.{c}]\n{_THREE_MASS_SENSORS[c]}\n\n" for c in measured)
    return _THREE_MASS.format(measured=", ".join(f'"{c}"' for c in measured), sensors=sensors)


def measured_only(text, measured, unmeasured):
    """``text`` (a topology with one ``measured = [...]`` line) measuring only
    ``measured``; the sensor tables of the coordinates ``unmeasured`` are
    removed (a table runs to the next blank line)."""
    import re

    text = re.sub(r"(?m)^measured\s*=\s*\[[^\]]*\]",
                  "measured = [" + ", ".join(f'"{c}"' for c in measured) + "]", text, count=1)
    for name in unmeasured:
        text = re.sub(rf"(?ms)^\[observer\.sensors\.{name}\]\n.*?(?:\n\n|\Z)", "", text)
    return text


__all__ += ["three_mass", "measured_only"]


def damped_gear(damper="1/2*B_g*(diff(theta_m)/N - diff(theta_g))^2", B_g=0.5,
                ext_on="theta_l"):
    """The rotary SEA with a massless gearbox output ``theta_g`` (see above) whose
    gearbox spring K_g has a damper ``B_g`` across it (``damper``, a dissipation
    term): ``theta_g`` is a first-order state. By hand, with ``x = [theta_m,
    theta_g, theta_l, theta_m_dot, theta_l_dot, tau_ext]``::

        theta_g' = theta_m'/N + (K_g/B_g)(theta_m/N - theta_g) - (K_t/B_g)(theta_g - theta_l)
        J_m theta_m'' = tau_m - B_m theta_m' - (K_t/N)(theta_g - theta_l)
        J_l theta_l'' = tau_ext - B_l theta_l' + K_t (theta_g - theta_l)

    (the massless node passes the series spring's torque to the motor)."""
    springs = ('K_g = { value = 600.0, unit = "N*m/rad", description = "gearbox stiffness" }\n'
               'K_t = { value = 300.0, unit = "N*m/rad", description = "series spring" }\n'
               f'B_g = {{ value = {B_g!r}, unit = "N*m*s/rad", description = "gearbox damping" }}')
    potential = "1/2*K_g*(theta_m/N - theta_g)^2 + 1/2*K_t*(theta_g - theta_l)^2"
    return _MASSLESS_GEAR.format(
        springs=springs, potential=potential, ext_on=ext_on,
        gear='theta_g = { unit = "rad", description = "gearbox output (no inertia)" }\n',
        gear_kinetic="", gear_damping=f" + {damper}",
        independent='"theta_m", "theta_g", "theta_l"')


__all__ += ["damped_gear"]


def two_node_gear():
    """The rotary SEA with two massless nodes ``theta_a``, ``theta_b`` in the
    gearbox (springs K_g, K_g, K_t in series) and a damper between the nodes
    only: their damping block is singular (the nodes' sum has no rate)."""
    springs = ('K_g = { value = 600.0, unit = "N*m/rad", description = "gearbox stiffness" }\n'
               'K_t = { value = 300.0, unit = "N*m/rad", description = "series spring" }\n'
               'B_g = { value = 0.5, unit = "N*m*s/rad", description = "node damper" }')
    potential = ("1/2*K_g*(theta_m/N - theta_a)^2 + 1/2*K_g*(theta_a - theta_b)^2"
                 " + 1/2*K_t*(theta_b - theta_l)^2")
    return _MASSLESS_GEAR.format(
        springs=springs, potential=potential, ext_on="theta_l",
        gear=('theta_a = { unit = "rad", description = "first node (no inertia)" }\n'
              'theta_b = { unit = "rad", description = "second node (no inertia)" }\n'),
        gear_kinetic="", gear_damping=" + 1/2*B_g*(diff(theta_a) - diff(theta_b))^2",
        independent='"theta_m", "theta_a", "theta_b", "theta_l"')


__all__ += ["two_node_gear"]


# A link hanging on a series spring, held away from the origin: at theta_l the
# motor angle PENDULUM_SEA_HELD(theta_l) deflects the spring just enough to hold
# the link against gravity, with the holding torque K_s*(theta_m - theta_l).
# ``massless=True`` splits the spring in two around a node q_h without inertia
# (springs 2*K_s in series: the same stiffness).
_PENDULUM_SEA = """
[topology]
name = "{name}"
description = "a link hanging on a series spring, held away from the origin"
[parameters]
J_m = {{ value = {J_m!r}, unit = "kg*m^2", description = "rotor inertia" }}
B_m = {{ value = 0.05, unit = "N*m*s", description = "rotor friction" }}
K_s = {{ value = {K_s!r}, unit = "N*m", description = "series spring" }}
J_l = {{ value = 0.02, unit = "kg*m^2", description = "link inertia" }}
m = {{ value = 1.2, unit = "kg", description = "link mass" }}
l = {{ value = 0.3, unit = "m", description = "axis to the centre of mass" }}
g = {{ value = 9.81, unit = "m/s^2", description = "gravity", fixed = true }}
B_l = {{ value = 0.02, unit = "N*m*s", description = "link friction" }}
[coordinates]
theta_m = {{ unit = "rad", description = "motor angle" }}
{node}theta_l = {{ unit = "rad", description = "link angle from hanging" }}
[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*(J_l + m*l^2)*diff(theta_l)^2"
potential = "{spring} - m*g*l*cos(theta_l)"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2"
[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m", description = "motor torque" }}
tau_e = {{ unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque" }}
[model]
independent = [{independent}]
measured = ["theta_m", "theta_l"]
operating_point = {{ theta_m = {theta_m!r}, {node_point}theta_l = {theta_l!r} }}
[observer]
sample_time = {sample_time!r}
[observer.sensors.theta_m]
range = 6.283185307179586
counts = 65536
[observer.sensors.theta_l]
range = 6.283185307179586
counts = 65536
[observer.noise.random_walk]
tau_e = 10.0
[observer.noise.input]
tau_m = 1.0e-6
"""

#: the pendulum SEA's link: m*g*l (N*m) and its inertia about the axis (kg*m^2)
PENDULUM_SEA_GRAVITY = 1.2 * 9.81 * 0.3
PENDULUM_SEA_INERTIA = 0.02 + 1.2 * 0.3 ** 2


def pendulum_sea_held(theta_l, K_s=300.0):
    """The motor angle that holds the pendulum SEA's link at ``theta_l``."""
    import math
    return theta_l + PENDULUM_SEA_GRAVITY * math.sin(theta_l) / K_s


def pendulum_sea(theta_l=0.5, J_m=0.01, K_s=300.0, sample_time=1e-3, massless=False,
                 name="pendulum_sea"):
    """The pendulum SEA held at ``theta_l`` (rad; see above): by hand, with
    ``J_a = J_l + m l^2``::

        J_m theta_m'' = tau_m - B_m theta_m' - K_s (theta_m - theta_l)
        J_a theta_l'' = tau_e - B_l theta_l' + K_s (theta_m - theta_l) - m g l sin(theta_l)

    Its fast mode is about ``sqrt(K_s (1/J_m + 1/J_a))``: a small ``J_m`` makes
    it need Runge-Kutta sub-steps."""
    spring = ("1/2*(2*K_s)*(theta_m - q_h)^2 + 1/2*(2*K_s)*(q_h - theta_l)^2" if massless
              else "1/2*K_s*(theta_m - theta_l)^2")
    theta_m = float(pendulum_sea_held(theta_l, K_s))
    return _PENDULUM_SEA.format(
        name=name, J_m=J_m, K_s=K_s, sample_time=sample_time, spring=spring,
        theta_l=float(theta_l), theta_m=theta_m,
        node_point=f"q_h = {(theta_m + theta_l) / 2!r}, " if massless else "",
        node='q_h = { unit = "rad", description = "spring midpoint (no inertia)" }\n'
        if massless else "",
        independent='"theta_m", "q_h", "theta_l"' if massless else '"theta_m", "theta_l"')


__all__ += ["PENDULUM_SEA_GRAVITY", "PENDULUM_SEA_INERTIA", "pendulum_sea_held", "pendulum_sea"]
