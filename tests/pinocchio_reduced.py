"""The independent reference of the robot-model tests: Pinocchio loading a mapping's URDF directly,
every unmapped joint locked at the mapping's locked value (0 if not given), a ``palm_{side}`` frame
at each mapped palm pad."""

import numpy as np
import pinocchio as pin


def reduced_model(spec):
    """Pinocchio's model of ``spec``'s URDF with its locked joints fixed and its palm frames added."""
    full = pin.buildModelFromUrdf(str(spec.model.file))
    q_ref = pin.neutral(full)
    lock = []
    for jid in range(1, full.njoints):
        name = full.names[jid]
        if name not in spec.joint_names:
            lock.append(jid)
            q_ref[full.joints[jid].idx_q] = spec.locked_value(name)
    reduced = pin.buildReducedModel(full, lock, q_ref)
    for side in ("left", "right"):
        palm = spec.palms[side]
        body = reduced.frames[reduced.getFrameId(palm.body, pin.FrameType.BODY)]
        placement = body.placement * pin.SE3(np.eye(3), np.asarray(palm.pos))
        reduced.addFrame(pin.Frame(f"palm_{side}", body.parentJoint, reduced.getFrameId(palm.body),
                                   placement, pin.FrameType.OP_FRAME))
    return reduced
