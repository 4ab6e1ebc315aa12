"""Simulation of the paper's observer study (Section III-C, Figs. 9 and 10).

The plant is integrated numerically with scipy's ``solve_ivp`` (DOP853, tight
tolerances) one sample interval at a time, so the motor torque is exactly a
zero-order hold (it is a digital command) while the external force varies
continuously. The encoders are quantised; the observers run on the quantised
samples only. The plant may be a different topology from the observers'
model (two-mass observers on the unlumped plant reproduce Fig. 9).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .model import Model
from .observers import Designs

__all__ = ["CASES", "Case", "SimulationResult", "simulate", "run_observers", "rms"]


@dataclass(frozen=True)
class Case:
    """An excitation: sinusoidal external force and motor torque."""

    name: str
    description: str
    force_amplitude: float = 50.0      # N
    force_hz: float = 1.0
    torque_amplitude: float = 0.0      # N m
    torque_hz: float = 8.0
    duration: float = 3.0              # s
    settle: float = 1.0                # s excluded from the RMS

    def force(self, t):
        return self.force_amplitude * np.sin(2 * np.pi * self.force_hz * np.asarray(t))

    def torque(self, t):
        return self.torque_amplitude * np.sin(2 * np.pi * self.torque_hz * np.asarray(t))


CASES = {
    "paper-1": Case("paper-1", "external force 50 N at 1 Hz, no motor torque"),
    "paper-2": Case("paper-2", "external force 50 N at 1 Hz and motor torque 0.0552 N m at 8 Hz",
                    torque_amplitude=0.0552),
}


@dataclass(frozen=True)
class SimulationResult:
    case: Case
    t: np.ndarray
    true_force: np.ndarray
    estimates: dict            # name -> estimate at each sample
    measurements: np.ndarray   # quantised samples, (n_samples, n_measured)
    rms: dict = field(default_factory=dict)


def rms(error: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(error))))


def _plant_samples(plant: Model, case: Case, T: float, n_samples: int):
    """All coordinates of the plant at the sample instants, torque held per sample."""
    n = plant.n_dof
    A, input_columns, _ = plant.plant_state_space()
    known = [plant.all_inputs.index(u) for u in plant.inputs]
    estimated = [plant.all_inputs.index(u) for u in plant.estimated]
    b_torque = input_columns[:, known[0]] if known else np.zeros(2 * n)
    b_force = input_columns[:, estimated[0]]
    torque = case.torque(np.arange(n_samples) * T)
    x = np.zeros(2 * n)
    states = np.empty((n_samples, 2 * n))
    scale = np.maximum(np.abs(plant.embedding).max(axis=0), 1e-300)
    atol = np.concatenate([1e-14 / scale, 1e-12 / scale])
    for k in range(n_samples):
        states[k] = x
        held = b_torque * torque[k]

        def rhs(t, x):
            return A @ x + held + b_force * case.force(t)

        sol = solve_ivp(rhs, (k * T, (k + 1) * T), x, method="DOP853", rtol=1e-10, atol=atol)
        x = sol.y[:, -1]
    return states[:, :n] @ plant.embedding.T, torque


def run_observers(designs: Designs, torque: np.ndarray, measured: np.ndarray) -> dict:
    """KF, EFO and static (spring-force) estimates from sampled signals."""
    kf, efo = designs.kalman, designs.efo
    n_x = kf.Ad.shape[0]
    n_e = len(designs.model.estimated)
    x = np.zeros(n_x)
    xi = np.zeros((measured.shape[1], efo.order))
    u = torque.reshape(len(torque), -1)
    out_kf = np.empty(len(torque))
    out_efo = np.empty(len(torque))
    for k in range(len(torque)):
        y = measured[k]
        x = x + kf.M @ (y - kf.C @ x)
        out_kf[k] = x[n_x - n_e]
        x = kf.Ad @ x + kf.Bd @ u[k]
        out_efo[k] = np.einsum("jk,jk->", efo.G[0], xi) + efo.H[0] @ y
        xi = xi @ efo.Af.T + np.outer(y, efo.bf)
    static = measured @ efo.operator[0][0]
    return {"spring": static, "efo": out_efo, "kf": out_kf}


def simulate(designs: Designs, plant: Model, case: Case, quantise: bool = True) -> SimulationResult:
    """Run one case: integrate the plant, sample and quantise, run the observers."""
    T = designs.kalman.sample_time
    n_samples = int(round(case.duration / T)) + 1
    coordinates, torque = _plant_samples(plant, case, T, n_samples)
    missing = [name for name in designs.model.outputs if name not in plant.coordinates]
    if missing:
        raise ValueError(f"the plant has no coordinate {missing[0]}")
    columns = [plant.coordinates.index(name) for name in designs.model.outputs]
    measured = coordinates[:, columns]
    if quantise:
        steps = np.array([designs.spec.sensor_steps[name] for name in designs.model.outputs])
        measured = np.round(measured / steps) * steps
    t = np.arange(n_samples) * T
    estimates = run_observers(designs, torque, measured)
    true_force = case.force(t)
    settled = t >= case.settle
    errors = {name: rms(est[settled] - true_force[settled]) for name, est in estimates.items()}
    return SimulationResult(case, t, true_force, estimates, measured, errors)


def figure(results: dict, title: str = ""):
    """Estimates and errors like the paper's Figs. 9/10: one column per case.

    ``results`` maps a label to a :class:`SimulationResult`.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(results), figsize=(6 * len(results), 6), squeeze=False,
                             sharex=True)
    styles = {"spring": ("spring force $K_s x_s$", "tab:gray"), "efo": ("EFO", "tab:blue"),
              "kf": ("KF", "tab:red")}
    for col, (label, r) in enumerate(results.items()):
        top, bottom = axes[0, col], axes[1, col]
        top.plot(r.t, r.true_force, "k", lw=2, label="true $F_{ext}$")
        for name, est in r.estimates.items():
            text, color = styles.get(name, (name, None))
            top.plot(r.t, est, color=color, lw=1, label=text)
            bottom.plot(r.t, est - r.true_force, color=color, lw=1,
                        label=f"{text}: RMS {r.rms[name]:.2f} N")
        top.set_title(f"{label}: {r.case.description}", fontsize=9)
        top.set_ylabel("force [N]")
        bottom.set_ylabel("estimation error [N]")
        bottom.set_xlabel("time [s]")
        bottom.axvspan(0, r.case.settle, color="0.92", zorder=0)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
