"""The thesis's model of the Bravo 7 built into Pinocchio here, independently of bravo7's code.

Every number is read from the thesis (../shared/seed), Appendix D, the MATLAB code its results come
from: the homogeneous matrices A1..A6 (lines 36-59) with d and a of lines 30-31 (mm), the COMs
``rci`` of lines 73-78 (mm, frame i, with line 74's z = -57 mm), the inertia tensors ``I`` of lines
108-113 (kg mm^2, about the COM, frame i: line 120 rotates them as R I R^T), and the masses of lines
129-134 (kg). Converted here to m and kg m^2. Appendix D's gravity vector is (0, 0, gz) with
P = sum m g^T r: with gz = -9.81 its G(q) is minus the holding torque (see docs/models.md); this
module uses Pinocchio's physical convention, gravity (0, 0, -9.81).

Pinocchio's frames: joint i turns about the z axis of DH frame i-1, so the placement of joint i+1 in
joint i is A_i at q_i = 0, and body i (given in DH frame i) is placed in joint i by the same matrix.
"""

import numpy as np

MM = 1e-3
# Lines 30-31.
D_MM = [107.4, 0.0, 0.0, -160.0, 0.0, -223.5]
A_MM = [46.0, 293.6, 40.8, 40.8, 40.8, 0.0]


def appendix_d_a_at_zero(i):
    """A_{i+1} of lines 36-59 at q = 0 (c = 1, s = 0), in metres."""
    # The rotation blocks of A1..A6 at c = 1, s = 0, read off the listing.
    rotations = [
        [[1, 0, 0], [0, 0, -1], [0, 1, 0]],   # A1: [c 0 s; s 0 -c; 0 1 0]
        [[1, 0, 0], [0, 1, 0], [0, 0, 1]],    # A2: [c -s 0; s c 0; 0 0 1]
        [[1, 0, 0], [0, 0, 1], [0, -1, 0]],   # A3: [c 0 -s; s 0 c; 0 -1 0]
        [[1, 0, 0], [0, 0, 1], [0, -1, 0]],   # A4
        [[1, 0, 0], [0, 0, 1], [0, -1, 0]],   # A5
        [[1, 0, 0], [0, 0, -1], [0, 1, 0]],   # A6: [c 0 s; s 0 -c; 0 1 0]
    ]
    t = np.eye(4)
    t[:3, :3] = rotations[i]
    t[:3, 3] = [A_MM[i] * MM, 0.0, D_MM[i] * MM]  # (a c, a s, d) at c = 1
    return t


# Lines 73-78, mm.
COM_MM = [[-18, -4, -1], [17, -7, -57], [117, 15, 6], [22, -29, 1], [18, 6, -117], [20, -24, 1]]
# Lines 108-113, kg mm^2.
INERTIA_KG_MM2 = [
    [[2108, 182, -15], [182, 2573, -21], [-15, -21, 3483]],
    [[11442, -484, 3405], [-484, 12980, -1265], [3405, -1265, 3202]],
    [[3960, 4200, 3204], [4200, 69099, -24], [3204, -24, 70450]],
    [[3213, -1548, -31], [-1548, 2327, 6], [-31, 6, 4340]],
    [[21232, 330, -3738], [330, 22252, -1278], [-3738, -1278, 2054]],
    [[2430, -1144, -40], [-1144, 2026, 11], [-40, 11, 3330]],
]
# Lines 129-134, kg.
MASS = [1.25, 1.55, 1.98, 1.14, 1.14, 1.03]


def build(pin):
    """A ``pinocchio.Model`` of Appendix D with an operational frame 'tip' = DH frame 6."""
    model = pin.Model()
    model.name = "thesis_appendix_d"
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    parent, placement = 0, pin.SE3.Identity()
    for i in range(6):
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"q{i + 1}")
        frame_i = pin.SE3(appendix_d_a_at_zero(i))  # joint frame i <- DH frame i
        body = pin.Inertia(MASS[i], np.array(COM_MM[i], float) * MM, np.array(INERTIA_KG_MM2[i], float) * MM * MM)
        model.appendBodyToJoint(joint, frame_i.act(body), pin.SE3.Identity())
        parent, placement = joint, frame_i
    model.addFrame(pin.Frame("tip", parent, placement, pin.FrameType.OP_FRAME))
    return model
