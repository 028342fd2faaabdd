"""`ros2 run quad_sim world`: several vehicles in one world, on one simulated clock, in lockstep.

    ros2 run quad_sim world --ros-args -p vehicles:="[uav1, uav2, uav3]" --params-file world.yaml

One process hosts a ``/world`` node and one plant node per vehicle, ``/<name>/plant``, each
with its own parameters (the plant's, less the clock: ``ros2 param describe /uav1/plant
mass_scale``; a params file sets them per node, ``/uav1/plant: ros__parameters: ...``, or for
every vehicle at once with ``/**/plant``), services (``/<name>/reset``,
``/<name>/inject_disturbance``) and topics (``/<name>/odom``, ``cmd``, ``status``,
``disturbance``, ``pose``; tf frames ``<name>/base_link``). The ``/world`` node holds what is
one for the whole world: ``/clock`` (its only publisher), the ``start`` service (``/start``)
and the clock parameters ``control_rate_hz``, ``lockstep``, ``real_time_factor``,
``resend_period``, ``autostart``, ``stop_time``.

Lockstep across the world (quad_sim.lockstep): step k advances only when every vehicle that
has not crashed has its command for step k; then all vehicles are integrated and all their
odometries published. A crashed vehicle keeps falling under its own physics (motors
stopped), its odometry stamped on the world clock and its status saying crashed, but the world
no longer waits for its commands, so the others fly on. A vehicle's ``reset`` re-places it at
the next step on the running clock (the other vehicles' time cannot go back); a lone plant's
reset (a vehicle alone in its world) takes the clock back to step 0 instead.

Why the synchronisation lives here, in one process: one process owns the clock and every
state, so no vehicle can run ahead in simulated time by construction; the order in which
commands arrive cannot change any state (each vehicle's step depends on its own command
alone, and no step integrates before all are in), so runs are as bit-identical as for one
vehicle; and it costs no extra message per step, where a clock master coordinating N plant
processes would add a round trip to every step.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from rclpy.node import Node
from quad_util.config import READ_ONLY, check_settings, setting
from quad_util.node import run_node
from quad_util.params import LiveParameters, ParameterError

from .plant_node import CLOCK_FIELDS, ClockParameters, PlantNode, World, hot_path_executor

# A ROS namespace without its leading '/': tokens of letters, digits and '_', not starting
# with a digit, joined by single '/'.
_NAMESPACE = re.compile(r'[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*')


def vehicle_namespace(name: str) -> str:
    """The absolute namespace of a vehicle name (``uav1`` or ``/uav1`` -> ``/uav1``); ValueError
    for a name that is no ROS namespace."""
    stripped = name.strip()
    bare = stripped[1:] if stripped.startswith('/') else stripped
    if not _NAMESPACE.fullmatch(bare):
        raise ValueError(f'vehicle name {name!r} is not a ROS namespace (letters, digits and _, '
                         "not starting with a digit, tokens joined by '/')")
    return '/' + bare


@dataclass(frozen=True)
class WorldParameters(ClockParameters):
    """The world node's parameters: its vehicles and the clock they share (``ros2 param
    describe /world vehicles``)."""

    vehicles: tuple = setting(('uav1',), 'vehicle names: one plant node /<name>/plant per name, its '
                              'topics, services and frames under the name', items=str, change=READ_ONLY)

    def __post_init__(self) -> None:
        check_settings(self)
        if not self.vehicles:
            raise ValueError('vehicles is empty: name at least one, e.g. vehicles:="[uav1, uav2]"')
        namespaces = [vehicle_namespace(name) for name in self.vehicles]
        repeated = sorted({ns for ns in namespaces if namespaces.count(ns) > 1})
        if repeated:
            raise ValueError(f'vehicles names {", ".join(repeated)} more than once: each vehicle needs its '
                             'own namespace')

    @property
    def namespaces(self) -> list[str]:
        return [vehicle_namespace(name) for name in self.vehicles]


class WorldNode(Node):
    """The ``/world`` node: the world's clock, and the plant nodes of its vehicles (hosted)."""

    def __init__(self, **kwargs):
        super().__init__('world', **kwargs)
        self.params = LiveParameters(self, {'': WorldParameters}, apply=self._apply)
        p = self.params['']
        self.hosted_nodes: list[PlantNode] = []
        for namespace in p.namespaces:
            try:
                vehicle = PlantNode(clock=p, namespace=namespace, context=self.context)
            except ParameterError as exc:
                raise ParameterError(f'{namespace}/plant: {exc}') from None
            self.hosted_nodes.append(vehicle)
            if vehicle.get_namespace() != namespace or vehicle.get_name() != 'plant':
                # A process-wide __ns or __node remapping would rename every vehicle alike.
                raise ParameterError(f'vehicle {namespace} became {vehicle.get_fully_qualified_name()}: do not '
                                     'remap __ns or __node of a world; give the vehicles full names instead '
                                     '(vehicles:="[team1/uav1, team1/uav2]")')
        self.world = World(self, p, self.hosted_nodes)
        self.get_logger().info(
            f'world ready: {len(self.hosted_nodes)} vehicle(s) {", ".join(p.namespaces)} on one clock '
            f"({'lockstep' if p.lockstep else 'free-running x%.2f' % p.real_time_factor}, "
            f'{p.control_rate_hz:g} Hz); /clock from /world'
            + ('' if p.autostart else "; waiting for the 'start' service"))

    def _apply(self, changes) -> None:
        fields = {f for c in changes for f in c.fields}
        if fields & CLOCK_FIELDS:
            self.world.apply_clock(self.params[''], fields & CLOCK_FIELDS)


def main(args=None):
    run_node(WorldNode, 'world', args, executor_factory=lambda node: hot_path_executor(node.world))


if __name__ == '__main__':
    main()
