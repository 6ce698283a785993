"""Engine look-up tables and their guarded inverses (paper eqs 2-4, 9-10, 14).

The paper treats the net torque ``T'_net(w, m_a)`` and the cylinder air flow
``mdot_ao(w, m_a)`` as manufacturer look-up tables, and ``TC(alpha)`` and
``PRI(Pm/Pa)`` as normalised throttle-flow curves.  :class:`EngineMaps` holds
all four as tables (loaded from a YAML file made by
``tools/generate_engine_maps.py``), interpolates them linearly (bilinearly for
the two-dimensional ones) and inverts them.

The tables are validated at load, and every problem found is reported, one
line each: a file that is not text or not YAML, a missing or non-numeric
entry, a value that is not finite, a grid that is not strictly increasing,
``T'_net`` or ``mdot_ao`` not strictly increasing in ``m_a`` on some speed row,
``TC`` not strictly increasing, ``PRI`` not strictly decreasing.  A convex
combination of strictly increasing rows is strictly increasing, so the
bilinear interpolant is invertible in ``m_a`` at every speed, which is what the
controller's inversion (eq 10) needs.

:meth:`EngineMaps.on` gives a :class:`MapsView` on one numerical backend
(:mod:`throttle_core.ops`): Python floats for the node graph, numpy arrays of
draws for batches.  Outside a grid the tables are held at their edge values
(no extrapolation).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from . import ops
from .units import R_AIR

#: The constants a map file carries beside its tables.
CONSTANTS = ("manifold_volume_m3", "ambient_pressure_pa", "displacement_m3")


class MapError(ValueError):
    """An engine map file that is missing, malformed or not invertible (one line per problem)."""


def _array(data, key, errors, ndim):
    if key not in data:
        errors.append(f"no '{key}'")
        return None
    try:
        values = np.asarray(data[key], dtype=float)
    except (TypeError, ValueError):
        errors.append(f"'{key}' is not numeric")
        return None
    if values.ndim != ndim:
        errors.append(f"'{key}' must be a {'list' if ndim == 1 else 'table'} of numbers")
        return None
    if not np.all(np.isfinite(values)):
        errors.append(f"'{key}' has a value that is not finite")
        return None
    return values


def _grid(data, key, errors):
    values = _array(data, key, errors, 1)
    if values is None:
        return None
    if values.size < 2:
        errors.append(f"'{key}' needs at least 2 points")
        return None
    if not np.all(np.diff(values) > 0.0):
        errors.append(f"'{key}' must be strictly increasing")
        return None
    return values


def _table(data, key, shape, errors):
    values = _array(data, key, errors, len(shape))
    if values is not None and values.shape != shape:
        errors.append(f"'{key}' has shape {values.shape}, the grids need {shape}")
        return None
    return values


def validate_map_data(data) -> tuple[list[str], dict]:
    """Check the mapping of a map file; return (problems, parsed arrays)."""
    if not isinstance(data, dict):
        return ["the file must hold a mapping at its top level"], {}
    errors: list[str] = []
    out = {
        "speed": _grid(data, "speed_grid_rad_s", errors),
        "mass": _grid(data, "mass_grid_kg", errors),
        "tc_angle": _grid(data, "tc_angle_rad", errors),
        "pri_ratio": _grid(data, "pri_ratio", errors),
    }
    if out["speed"] is not None and out["mass"] is not None:
        shape = (out["speed"].size, out["mass"].size)
        for key, name in (("net_torque_nm", "torque"), ("cylinder_flow_kg_s", "flow")):
            table = out[name] = _table(data, key, shape, errors)
            if table is not None:
                bad = np.nonzero(~np.all(np.diff(table, axis=1) > 0.0, axis=1))[0]
                if bad.size:
                    errors.append(
                        f"'{key}' is not strictly increasing in air mass at speed "
                        f"{out['speed'][bad[0]]:.1f} rad/s: the controller could not invert it"
                    )
    if out["tc_angle"] is not None:
        tc = out["tc_value"] = _table(data, "tc_value", out["tc_angle"].shape, errors)
        if tc is not None and not np.all(np.diff(tc) > 0.0):
            errors.append("'tc_value' must be strictly increasing in throttle angle")
        elif tc is not None and (tc[0] < 0.0 or tc[-1] > 1.0 + 1e-12):
            errors.append("'tc_value' must lie in [0, 1]")
    if out["pri_ratio"] is not None:
        pri = out["pri_value"] = _table(data, "pri_value", out["pri_ratio"].shape, errors)
        if pri is not None and not np.all(np.diff(pri) < 0.0):
            errors.append("'pri_value' must be strictly decreasing in pressure ratio")
    for key in CONSTANTS:
        try:
            value = float(data[key])
        except KeyError:
            errors.append(f"no '{key}'")
            continue
        except (TypeError, ValueError):
            errors.append(f"'{key}' is not a number")
            continue
        if not (math.isfinite(value) and value > 0.0):
            errors.append(f"'{key}' must be a positive number, got {value}")
        out[key] = value
    return errors, out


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

    def __init__(
        self,
        speed_grid,
        mass_grid,
        net_torque,
        cylinder_flow,
        tc_angle,
        tc_value,
        pri_ratio,
        pri_value,
        manifold_volume,
        ambient_pressure,
        displacement,
        description="",
    ):
        self.speed_grid = np.asarray(speed_grid, dtype=float)
        self.mass_grid = np.asarray(mass_grid, dtype=float)
        self.torque_table = ops.Table2D(speed_grid, mass_grid, net_torque)
        self.flow_table = ops.Table2D(speed_grid, mass_grid, cylinder_flow)
        self.tc_table = ops.Table1D(tc_angle, tc_value)
        self.tc_inverse_table = ops.Table1D(tc_value, tc_angle)
        self.pri_table = ops.Table1D(pri_ratio, pri_value)
        self.manifold_volume = float(manifold_volume)
        self.ambient_pressure = float(ambient_pressure)
        self.displacement = float(displacement)
        self.description = str(description)
        self._views: dict = {}

    @property
    def tc_angle(self) -> np.ndarray:
        """Plate angles of the ``TC`` table [rad]: its first and last are the plate stops."""
        return self.tc_table.xs

    # ----------------------------------------------------------------- loading
    @classmethod
    def from_dict(cls, data) -> "EngineMaps":
        """Build and validate from the mapping stored in a map file."""
        errors, a = validate_map_data(data)
        if errors:
            raise MapError("\n".join(errors))
        return cls(
            a["speed"],
            a["mass"],
            a["torque"],
            a["flow"],
            a["tc_angle"],
            a["tc_value"],
            a["pri_ratio"],
            a["pri_value"],
            a["manifold_volume_m3"],
            a["ambient_pressure_pa"],
            a["displacement_m3"],
            str(data.get("description", "")),
        )

    @classmethod
    def from_file(cls, path) -> "EngineMaps":
        """Load and validate a map file (YAML); every problem is one line of the MapError."""
        path = Path(path)
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise MapError(f"{path}: cannot read the engine map: {exc.strerror}") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise MapError(f"{path}: not a text file (a YAML engine map was expected)") from None
        if "\x00" in text:
            raise MapError(f"{path}: not a text file (a YAML engine map was expected)")
        try:
            data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise MapError(f"{path}: not valid YAML{where} (truncated or damaged?)") from None
        try:
            return cls.from_dict(data)
        except MapError as exc:
            raise MapError("\n".join(f"{path}: {line}" for line in str(exc).splitlines())) from None

    def on(self, xp) -> "MapsView":
        """The maps evaluated on backend ``xp`` (see :mod:`throttle_core.ops`)."""
        key = (xp.name, xp.n)
        if key not in self._views:
            self._views[key] = MapsView(self, xp)
        return self._views[key]

    # ------------------------------------------------------------ gas law (2)
    def pressure(self, air_mass, temperature):
        """Manifold pressure [Pa] from air mass [kg] and temperature [K] (eq 2)."""
        return air_mass * R_AIR * temperature / self.manifold_volume

    def air_mass(self, pressure, temperature):
        """Manifold air mass [kg] from pressure [Pa] and temperature [K] (eq 2, footnote 1)."""
        return pressure * self.manifold_volume / (R_AIR * temperature)


class MapsView:
    """The tables of :class:`EngineMaps` evaluated on one backend ``xp``."""

    def __init__(self, maps: EngineMaps, xp):
        self.maps = maps
        self.xp = xp
        self.mass_grid = maps.mass_grid
        self.mass_min = float(maps.mass_grid[0])
        self.mass_max = float(maps.mass_grid[-1])
        self.ambient_pressure = maps.ambient_pressure
        self.pressure = maps.pressure
        self.air_mass = maps.air_mass

    def torque(self, speed, mass):
        """``T'_net(w, m_a)`` [N m] at ``C_t = 1`` (eq 27)."""
        return self.xp.bilinear(self.maps.torque_table, speed, mass)

    def flow_out(self, speed, mass):
        """Cylinder air flow ``mdot_ao(w, m_a)`` [kg/s] (eqs 3, 15, 16).

        Inside the grid, the table.  Below its lowest speed or air mass the
        flow falls linearly to zero with each (a speed-density engine pumps
        ``mdot_ao ~ w * m_a``), where holding the edge value would have a
        stalled engine, or a closed plate, empty the manifold to vacuum.
        """
        xp, table = self.xp, self.maps.flow_table
        flow = xp.bilinear(table, speed, mass)
        w0, m0 = table.x_list[0], table.y_list[0]
        return flow * xp.clip(speed * (1.0 / w0), 0.0, 1.0) * xp.clip(mass * (1.0 / m0), 0.0, 1.0)

    def mass_for_torque(self, speed, torque):
        """Air mass [kg] giving ``T'_net = torque`` at ``speed`` (eq 10), saturated to the grid."""
        return self.xp.invert_rows(self.maps.torque_table, speed, torque)

    def mass_for_flow(self, speed, flow):
        """Air mass [kg] giving ``mdot_ao = flow`` at ``speed``, saturated to the grid."""
        return self.xp.invert_rows(self.maps.flow_table, speed, flow)

    def tc(self, angle):
        """``TC(alpha)`` [1] of the plate angle [rad] (eq 4)."""
        return self.xp.interp(angle, self.maps.tc_table)

    def tc_inverse(self, value):
        """Plate angle [rad] giving ``TC = value`` (eq 14); clamped to the table's range."""
        return self.xp.interp(value, self.maps.tc_inverse_table)

    def pri(self, ratio):
        """``PRI(Pm/Pa)`` [1] (eq 4); 0 at and above ``Pm = Pa`` (no reverse flow)."""
        return self.xp.interp(ratio, self.maps.pri_table)

    def flow_in(self, max_flow, angle, pressure):
        """Throttle air flow ``MAX * TC(alpha) * PRI(Pm/Pa)`` [kg/s] (eq 4)."""
        return max_flow * self.tc(angle) * self.pri(pressure / self.ambient_pressure)

    def steady_state(self, speed, torque, max_flow, temperature, ct=1.0):
        """Air mass [kg] and plate angle [rad] that hold ``C_t*T'_net = torque`` at ``speed``.

        In equilibrium ``dm_a/dt = 0`` (throttle flow equals cylinder flow,
        eq 3) and the net torque balances the load (eq 1).  The plate angle is
        clamped to the ``TC`` table's range.
        """
        mass = self.mass_for_torque(speed, torque / ct)
        flow = self.flow_out(speed, mass)
        pri = self.pri(self.pressure(mass, temperature) / self.ambient_pressure)
        return mass, self.tc_inverse(flow / (max_flow * pri))
