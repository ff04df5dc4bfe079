"""The world's referee-box events as llsf_msgs protobuf messages (2016-1 wire types).

These go to the referee box's TCP port exactly as the 2016 Gazebo plugins sent them:
SetMachineState (AVAILABLE, DELIVERED, RETRIEVED), MachineAddBase for a ring station's slide,
SetOrderDeliveredByColor when a delivery station takes a product, and SimTimeSync for the clock.
"""

from __future__ import annotations

from google.protobuf.message import Message

from physics_sim.stations import DeliveryReport, MachineStateReport, RefboxReport, SlideBaseReport
from wireformat.msgs.llsf_msgs import MachineCommands_pb2, OrderInfo_pb2, SimTimeSync_pb2
from wireformat.timestamps import set_time_ns


def to_refbox_message(report: RefboxReport) -> Message:
    """The protobuf message that tells the referee box about ``report``."""
    if isinstance(report, MachineStateReport):
        return MachineCommands_pb2.SetMachineState(
            machine_name=report.machine,
            state=int(report.state),  # type: ignore[arg-type]
        )
    if isinstance(report, SlideBaseReport):
        return MachineCommands_pb2.MachineAddBase(machine_name=report.machine)
    if isinstance(report, DeliveryReport):
        return OrderInfo_pb2.SetOrderDeliveredByColor(
            team_color=int(report.team),  # type: ignore[arg-type]
            base_color=int(report.base),  # type: ignore[arg-type]
            ring_colors=list(report.rings),  # type: ignore[arg-type]
            cap_color=int(report.cap),  # type: ignore[arg-type]
        )
    raise TypeError(f"not a referee-box report: {report!r}")


def sim_time_sync(time_ns: int, real_time_factor: float, paused: bool) -> Message:
    """SimTimeSync (2000:327): the simulator's clock for the referee box."""
    msg = SimTimeSync_pb2.SimTimeSync(real_time_factor=float(real_time_factor), paused=paused)
    set_time_ns(msg.sim_time, time_ns)
    return msg
