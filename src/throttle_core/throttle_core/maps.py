"""Engine look-up tables and their guarded inverses (paper eqs 2-4, 9-10, 14).

The paper treats the net torque ``T'_net(w, m_a)`` and the cylinder air flow
``mdot_ao(w, m_a)`` as manufacturer look-up tables, and ``TC(alpha)`` and
``PRI(Pm/Pa)`` as normalised throttle-flow curves.  :class:`EngineMaps` holds
all four as tables (loaded from a YAML file made by
``tools/generate_engine_maps.py``), interpolates them linearly (bilinearly for
the two-dimensional ones) and inverts them in closed form.

The tables are validated at load: every value finite, grids strictly
increasing, ``T'_net`` and ``mdot_ao`` strictly increasing in ``m_a`` on every
speed row, ``TC`` strictly increasing and ``PRI`` strictly decreasing.  A
convex combination of strictly increasing rows is strictly increasing, so the
bilinear interpolant is invertible in ``m_a`` at every speed, which is what the
controller's inversion (eq 10) needs.

Every method accepts scalars or numpy arrays of one shape (one entry per
Monte-Carlo draw) and returns arrays of that shape.  Outside a grid the tables
are held at their edge values (no extrapolation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .units import R_AIR


class MapError(ValueError):
    """An engine map file that is missing, malformed or not invertible."""


def _grid(data, key, minimum_length=2):
    try:
        values = np.asarray(data[key], dtype=float)
    except KeyError:
        raise MapError(f"engine map has no '{key}'") from None
    except (TypeError, ValueError) as exc:
        raise MapError(f"engine map '{key}' is not numeric: {exc}") from None
    if values.ndim != 1 or values.size < minimum_length:
        raise MapError(f"engine map '{key}' must be a list of at least {minimum_length} numbers")
    if not np.all(np.isfinite(values)):
        raise MapError(f"engine map '{key}' has a value that is not finite")
    if not np.all(np.diff(values) > 0.0):
        raise MapError(f"engine map '{key}' must be strictly increasing")
    return values


def _table(data, key, shape):
    try:
        values = np.asarray(data[key], dtype=float)
    except KeyError:
        raise MapError(f"engine map has no '{key}'") from None
    except (TypeError, ValueError) as exc:
        raise MapError(f"engine map '{key}' is not a numeric table: {exc}") from None
    if values.shape != shape:
        raise MapError(f"engine map '{key}' has shape {values.shape}, the grids need {shape}")
    if not np.all(np.isfinite(values)):
        raise MapError(f"engine map '{key}' has a value that is not finite")
    return values


def _cell(grid, x):
    """Index of the grid cell holding x (clamped) and the fraction inside it."""
    # minimum/maximum rather than np.clip: the same result, several times faster on
    # the small arrays of a single run, where call overhead is the cost.
    x = np.minimum(np.maximum(x, grid[0]), grid[-1])
    i = np.minimum(np.searchsorted(grid, x, side="right") - 1, grid.size - 2)
    lo = grid[i]
    frac = (x - lo) / (grid[i + 1] - lo)
    return i, frac


@dataclass(frozen=True)
class EngineMaps:
    """The engine's tables and constants, validated.

    Parameters
    ----------
    speed_grid : (n_w,) array, rad/s
    mass_grid : (n_m,) array, kg of air in the manifold
    net_torque : (n_w, n_m) array, N m; ``T'_net``, the torque at ``C_t = 1`` (eq 27)
    cylinder_flow : (n_w, n_m) array, kg/s; ``mdot_ao`` (speed-density)
    tc_angle : (n_a,) array, rad; throttle plate angle
    tc_value : (n_a,) array, 1; ``TC(alpha)``, 0 (closed) to 1 (flow saturated)
    pri_ratio : (n_r,) array, 1; ``Pm/Pa``
    pri_value : (n_r,) array, 1; ``PRI(Pm/Pa)``
    manifold_volume : float, m^3
    ambient_pressure : float, Pa
    displacement : float, m^3
    description : str
    """

    speed_grid: np.ndarray
    mass_grid: np.ndarray
    net_torque: np.ndarray
    cylinder_flow: np.ndarray
    tc_angle: np.ndarray
    tc_value: np.ndarray
    pri_ratio: np.ndarray
    pri_value: np.ndarray
    manifold_volume: float
    ambient_pressure: float
    displacement: float
    description: str = ""

    # ----------------------------------------------------------------- loading
    @classmethod
    def from_dict(cls, data) -> "EngineMaps":
        """Build and validate from the mapping stored in a map file."""
        if not isinstance(data, dict):
            raise MapError("engine map file must hold a mapping at its top level")
        speed = _grid(data, "speed_grid_rad_s")
        mass = _grid(data, "mass_grid_kg")
        torque = _table(data, "net_torque_nm", (speed.size, mass.size))
        flow = _table(data, "cylinder_flow_kg_s", (speed.size, mass.size))
        for key, table in (("net_torque_nm", torque), ("cylinder_flow_kg_s", flow)):
            bad = np.nonzero(~np.all(np.diff(table, axis=1) > 0.0, axis=1))[0]
            if bad.size:
                raise MapError(
                    f"engine map '{key}' is not strictly increasing in air mass at speed "
                    f"{speed[bad[0]]:.1f} rad/s: the controller could not invert it")
        tc_angle = _grid(data, "tc_angle_rad")
        tc_value = _table(data, "tc_value", tc_angle.shape)
        if not np.all(np.diff(tc_value) > 0.0):
            raise MapError("engine map 'tc_value' must be strictly increasing in throttle angle")
        if tc_value[0] < 0.0 or tc_value[-1] > 1.0 + 1e-12:
            raise MapError("engine map 'tc_value' must lie in [0, 1]")
        pri_ratio = _grid(data, "pri_ratio")
        pri_value = _table(data, "pri_value", pri_ratio.shape)
        if not np.all(np.diff(pri_value) < 0.0):
            raise MapError("engine map 'pri_value' must be strictly decreasing in pressure ratio")
        constants = {}
        for key in ("manifold_volume_m3", "ambient_pressure_pa", "displacement_m3"):
            try:
                value = float(data[key])
            except KeyError:
                raise MapError(f"engine map has no '{key}'") from None
            except (TypeError, ValueError):
                raise MapError(f"engine map '{key}' is not a number") from None
            if not (math.isfinite(value) and value > 0.0):
                raise MapError(f"engine map '{key}' must be a positive number, got {value}")
            constants[key] = value
        return cls(speed, mass, torque, flow, tc_angle, tc_value, pri_ratio, pri_value,
                   constants["manifold_volume_m3"], constants["ambient_pressure_pa"],
                   constants["displacement_m3"], str(data.get("description", "")))

    @classmethod
    def from_file(cls, path) -> "EngineMaps":
        """Load and validate a map file (YAML)."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise MapError(f"cannot read engine map '{path}': {exc.strerror}") from None
        try:
            data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        except yaml.YAMLError as exc:
            raise MapError(f"engine map '{path}' is not valid YAML: {exc}") from None
        try:
            return cls.from_dict(data)
        except MapError as exc:
            raise MapError(f"{path}: {exc}") from None

    # ------------------------------------------------------------ gas law (2)
    def pressure(self, air_mass, temperature):
        """Manifold pressure [Pa] from air mass [kg] and temperature [K] (eq 2)."""
        return air_mass * R_AIR * temperature / self.manifold_volume

    def air_mass(self, pressure, temperature):
        """Manifold air mass [kg] from pressure [Pa] and temperature [K] (eq 2, footnote 1)."""
        return pressure * self.manifold_volume / (R_AIR * temperature)

    # ------------------------------------------------------ two-dim. tables
    def __post_init__(self):
        # Per-cell coefficients of the bilinear interpolant, c0 + c1*fm + c2*fw + c3*fw*fm:
        # one indexing operation per evaluation instead of four.
        for name in ("net_torque", "cylinder_flow"):
            t = getattr(self, name)
            coeffs = np.stack([t[:-1, :-1], t[:-1, 1:] - t[:-1, :-1], t[1:, :-1] - t[:-1, :-1],
                               t[1:, 1:] - t[1:, :-1] - t[:-1, 1:] + t[:-1, :-1]], axis=-1)
            object.__setattr__(self, f"_{name}_cells", coeffs)

    def _bilinear(self, table, speed, mass):
        i, fw = _cell(self.speed_grid, np.asarray(speed, dtype=float))
        j, fm = _cell(self.mass_grid, np.asarray(mass, dtype=float))
        cells = self._net_torque_cells if table is self.net_torque else self._cylinder_flow_cells
        c = cells[i, j]
        c0, c1, c2, c3 = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
        return c0 + fm * c1 + fw * (c2 + fm * c3)

    def torque(self, speed, mass):
        """``T'_net(w, m_a)`` [N m] at ``C_t = 1`` (eq 27)."""
        return self._bilinear(self.net_torque, speed, mass)

    def flow_out(self, speed, mass):
        """Cylinder air flow ``mdot_ao(w, m_a)`` [kg/s] (eqs 3, 15, 16)."""
        return self._bilinear(self.cylinder_flow, speed, mass)

    def _invert_in_mass(self, table, speed, target):
        speed, target = np.broadcast_arrays(np.asarray(speed, dtype=float),
                                            np.asarray(target, dtype=float))
        i, fw = _cell(self.speed_grid, speed)
        rows = (1 - fw)[..., None] * table[i] + fw[..., None] * table[i + 1]
        j = np.clip(np.sum(rows < target[..., None], axis=-1) - 1, 0, self.mass_grid.size - 2)
        lo = np.take_along_axis(rows, j[..., None], axis=-1)[..., 0]
        hi = np.take_along_axis(rows, (j + 1)[..., None], axis=-1)[..., 0]
        frac = np.clip((target - lo) / (hi - lo), 0.0, 1.0)
        return self.mass_grid[j] + frac * (self.mass_grid[j + 1] - self.mass_grid[j])

    def mass_for_torque(self, speed, torque):
        """Air mass [kg] giving ``T'_net = torque`` at ``speed`` (eq 10), saturated to the grid."""
        return self._invert_in_mass(self.net_torque, speed, torque)

    def mass_for_flow(self, speed, flow):
        """Air mass [kg] giving ``mdot_ao = flow`` at ``speed``, saturated to the grid."""
        return self._invert_in_mass(self.cylinder_flow, speed, flow)

    # ------------------------------------------------------ throttle curves
    def tc(self, angle):
        """``TC(alpha)`` [1] of the plate angle [rad] (eq 4)."""
        return np.interp(angle, self.tc_angle, self.tc_value)

    def tc_inverse(self, value):
        """Plate angle [rad] giving ``TC = value`` (eq 14); clamped to the table's range."""
        return np.interp(value, self.tc_value, self.tc_angle)

    def pri(self, ratio):
        """``PRI(Pm/Pa)`` [1] (eq 4); 0 at and above ``Pm = Pa`` (no reverse flow)."""
        return np.interp(ratio, self.pri_ratio, self.pri_value)

    def flow_in(self, max_flow, angle, pressure):
        """Throttle air flow ``MAX * TC(alpha) * PRI(Pm/Pa)`` [kg/s] (eq 4)."""
        return max_flow * self.tc(angle) * self.pri(pressure / self.ambient_pressure)

    def steady_state(self, speed, torque, max_flow, temperature, ct=1.0):
        """Air mass [kg] and plate angle [rad] that hold ``C_t*T'_net = torque`` at ``speed``.

        In equilibrium ``dm_a/dt = 0`` (throttle flow equals cylinder flow,
        eq 3) and the net torque balances the load (eq 1).  The plate angle is
        clamped to the ``TC`` table's range.
        """
        mass = self.mass_for_torque(speed, np.asarray(torque, dtype=float) / ct)
        flow = self.flow_out(speed, mass)
        pri = self.pri(self.pressure(mass, temperature) / self.ambient_pressure)
        return mass, self.tc_inverse(flow / (max_flow * pri))
