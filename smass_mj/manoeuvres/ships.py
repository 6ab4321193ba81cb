"""The ships the manoeuvre and identification commands know, with their full scale.

- the built-in Nomoto presets of :data:`smass_mj.params.SHIP_PRESETS` (``smass``,
  ``frigate``, ``ideal``), whose full-scale length and speed are in
  ``scenarios/ships/full-scale.toml``;
- Nomoto presets as data, ``scenarios/ships/nomoto/NAME.toml`` (named ``NAME-nomoto``):
  a scenario ``[ship]`` table in world units plus a ``[full_scale]`` table (such as the
  one ``smass-mj identify --emit`` writes for an MMG ship);
- MMG ships, ``scenarios/ships/mmg/NAME.toml`` (named ``NAME-mmg``,
  :mod:`smass_mj.mmg.coefficients`).

Nomoto ships run in the engine; MMG ships run in the engine (:func:`engine_ship`: at the
default world scale) and in the MMG reference integrator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from smass_mj.errors import ScenarioError
from smass_mj.mmg.coefficients import MMG_DIR, MMGShip, load_mmg, mmg_presets
from smass_mj.mmg.hull import nomoto_fit, world_ship
from smass_mj.params import SHIP_PRESETS, ShipParams
from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios.schema import NOMOTO_SHIPS_DIR, nomoto_presets

SHIPS_DIR = SCENARIOS_DIR / "ships"
FULL_SCALE_FILE = SHIPS_DIR / "full-scale.toml"
NOMOTO_DIR = NOMOTO_SHIPS_DIR


@dataclass(frozen=True)
class ManoeuvringShip:
    """A ship to run manoeuvres on.

    Attributes:
        name: as on the command line (``smass``, ``kvlcc2-mmg``, ...).
        model: ``"nomoto"`` or ``"mmg"``.
        length_m, speed_ms: full-scale length L (m) and test speed V (m/s).
        rudder_limit: largest rudder angle (rad).
        nomoto: the engine's parameters (world units) of a Nomoto ship.
        mmg: the coefficients of an MMG ship.
        source: where the ship's data comes from.
    """

    name: str
    model: str
    length_m: float
    speed_ms: float
    rudder_limit: float
    nomoto: ShipParams | None = None
    mmg: MMGShip | None = None
    source: str = ""

    @property
    def l_over_v(self) -> float:
        """L/V (s) at full scale, the argument of the IMO overshoot limits."""
        return self.length_m / self.speed_ms

    @property
    def full_scale_time(self) -> float:
        """Full-scale seconds per second of the model that runs the ship."""
        if self.nomoto is None:
            return 1.0
        return self.l_over_v / (self.nomoto.length / self.nomoto.speed)


def _full_scale(r: Any, where: str) -> tuple[float, float, str]:
    r.check_keys({"length_m", "speed_ms", "source"})
    return (r.number("length_m", positive=True), r.number("speed_ms", positive=True),
            r.string("source", ""))


def _builtin(name: str) -> ManoeuvringShip:
    from smass_mj.scenarios import read_table
    from smass_mj.scenarios.reader import Reader

    table = read_table(FULL_SCALE_FILE)
    if name not in table:
        raise ScenarioError(f"{FULL_SCALE_FILE}: {name}: missing (the full scale of preset "
                            f"{name!r})")
    length, speed, source = _full_scale(Reader(str(FULL_SCALE_FILE), table[name], name), name)
    p = SHIP_PRESETS[name]
    return ManoeuvringShip(name, "nomoto", length, speed, p.rudder_limit, nomoto=p,
                           source=source)


def load_nomoto_file(path: Path, name: str | None = None) -> ManoeuvringShip:
    """A Nomoto ship from a data file: ``[ship]`` (a scenario's ship table, world units)
    and ``[full_scale]`` (length_m, speed_ms, source)."""
    from smass_mj.scenarios import read_table
    from smass_mj.scenarios.limits import check_ship
    from smass_mj.scenarios.reader import Reader
    from smass_mj.scenarios.schema import parse_ship

    data = read_table(path)
    r = Reader(str(path), data)
    r.check_keys({"name", "model", "description", "ship", "full_scale", "fit"})
    if r.string("model", "nomoto", ("nomoto",)) != "nomoto":
        r.fail("model", "must be 'nomoto'")
    if not r.has("ship"):
        r.fail("ship", "missing")
    if not r.has("full_scale"):
        r.fail("full_scale", "missing")
    ship = parse_ship(r.sub("ship"))
    check_ship(ship, str(path))  # named by this file, not by a scenario it sails in
    length, speed, source = _full_scale(r.sub("full_scale"), "full_scale")
    return ManoeuvringShip(name or f"{path.stem}-nomoto", "nomoto", length, speed,
                           ship.rudder_limit, nomoto=ship, source=source or str(path))


def from_mmg(m: MMGShip, name: str | None = None) -> ManoeuvringShip:
    return ManoeuvringShip(name or f"{m.name}-mmg", "mmg", m.length, m.approach_speed,
                           m.rudder_limit, mmg=m, source=m.source)


def ship_names() -> list[str]:
    return list(SHIP_PRESETS) + list(nomoto_presets()) + [f"{n}-mmg" for n in mmg_presets()]


def load_ship(name: str) -> ManoeuvringShip:
    """Resolve a ship name (see the module docstring) or a ``.toml`` path."""
    p = Path(name)
    if p.suffix == ".toml":
        if not p.exists():
            raise ScenarioError(f"{p}: no such file")
        from smass_mj.scenarios import read_table

        model = read_table(p).get("model", "nomoto")
        return from_mmg(load_mmg(p)) if model == "mmg" else load_nomoto_file(p)
    if name in SHIP_PRESETS:
        return _builtin(name)
    if name.endswith("-nomoto") and (NOMOTO_DIR / f"{name[:-7]}.toml").exists():
        return load_nomoto_file(NOMOTO_DIR / f"{name[:-7]}.toml", name)
    if name.endswith("-mmg") and (MMG_DIR / f"{name[:-4]}.toml").exists():
        return from_mmg(load_mmg(name[:-4]), name)
    raise ScenarioError(f"unknown ship {name!r} (ships: {', '.join(ship_names())}; or a "
                        ".toml file)")


# K', T' of an MMG ship without an identified Nomoto model: in a manoeuvre they are unused
# (they scale the observation's yaw rate and tune the target ships' autopilot)
UNIDENTIFIED_NOMOTO = (1.0, 1.0)


def engine_ship(ship: ManoeuvringShip, rps: float | None = None) -> ShipParams:
    """The engine's parameters of ``ship``: a Nomoto ship's own; an MMG ship at the default
    world scale (1 u = 250 m, 1 s = 13.9 s) with its propeller at ``rps`` (full-scale 1/s;
    default self-propulsion) and the K, T of its identified Nomoto model
    (``scenarios/ships/nomoto/NAME.toml``) if it has one."""
    if ship.mmg is None:
        assert ship.nomoto is not None
        return ship.nomoto
    k_prime, t_prime = nomoto_fit(ship.mmg.name) or UNIDENTIFIED_NOMOTO
    return world_ship(ship.mmg, k_prime=k_prime, t_prime=t_prime, rps=rps,
                      preset=ship.mmg.name)


SHIP_SCALES = ("scenario", "preset")


def in_place_of(ship: ManoeuvringShip, own: ShipParams, scale: str = "scenario") -> ShipParams:
    """The engine's parameters of ``ship`` sailing in place of a scenario's ship ``own``.

    ``scale="scenario"``: at ``own``'s length and speed (u, u/s), so the ship keeps its
    own non-dimensional manoeuvring (K' = K L / U, T' = T U / L, the steering-gear rate
    per L/U, the beam per L; an MMG ship its whole model) in a layout drawn for ``own``;
    ``"preset"``: at the preset's own world size (:func:`engine_ship`).
    """
    if scale not in SHIP_SCALES:
        raise ValueError(f"ship scale must be one of {', '.join(SHIP_SCALES)}, got {scale!r}")
    p = engine_ship(ship)
    if scale == "preset" or (p.length, p.speed) == (own.length, own.speed):
        return p
    L, U = own.length, own.speed
    if ship.mmg is not None:
        k_prime, t_prime = nomoto_fit(ship.mmg.name) or UNIDENTIFIED_NOMOTO
        return world_ship(ship.mmg, k_prime=k_prime, t_prime=t_prime, length=L, speed=U,
                          mass=p.mass, preset=ship.mmg.name)
    ratio = (p.length / p.speed) / (L / U)  # the preset's L/U per the scenario ship's
    return replace(p, length=L, beam=p.beam * L / p.length, speed=U,
                   K=p.K * p.length / p.speed * U / L, T=p.T * p.speed / p.length * L / U,
                   rudder_rate=p.rudder_rate * ratio)


def check_rudder(ship: ManoeuvringShip, rudder_deg: float, field: str = "--rudder") -> float:
    """A rudder angle in degrees, checked against the ship's limit; returns rad."""
    if not math.isfinite(rudder_deg) or rudder_deg <= 0:
        raise ValueError(f"{field}: must be a positive angle in degrees, got {rudder_deg:g}")
    limit = math.degrees(ship.rudder_limit)
    if rudder_deg > limit + 1e-9:
        raise ValueError(f"{field}: {rudder_deg:g} deg is beyond {ship.name}'s rudder limit "
                         f"of {limit:g} deg")
    if ship.model == "nomoto" and rudder_deg > 45.0 + 1e-9:
        raise ValueError(f"{field}: {rudder_deg:g} deg is beyond the env's continuous "
                         "action range of 45 deg")
    return math.radians(rudder_deg)
