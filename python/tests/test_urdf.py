"""URDF import from Python: the manufacturer's files, and paths, XML text and os.PathLike."""

import numpy as np

import bravo7
from conftest import MK1_URDF, random_q, reference_file


def test_mk1_urdf_matches_bravo7_through_the_encoder_map():
    MK1 = reference_file(MK1_URDF)
    arm = bravo7.Robot.from_urdf(MK1, base_link="base_link", tip_link="bravo_jaws_base_link")
    assert arm.dof == 6 and any("repeated identical <origin>" in n for n in arm.import_notes)
    model = bravo7.Robot.bravo7()
    readings = random_q(arm, np.random.default_rng(8), 500)
    # Documented alignment (docs/models.md): DH frame 0 = base_link · Trans(66.5, 0, 36.8) mm;
    # DH frame 6 = jaw base link · Rz(pi/2).
    base = np.eye(4)
    base[:3, 3] = [0.0665, 0.0, 0.0368]
    rz = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    worst = 0.0
    for r in readings:
        t_urdf = arm.fk(r) @ rz
        t_dh = base @ model.frame_pose(model.encoder_to_q(r), 6)
        worst = max(worst, np.linalg.norm(t_urdf[:3, 3] - t_dh[:3, 3]))
    assert worst < 0.012, worst


def test_urdf_text_and_path_give_the_same_model():
    MK1 = reference_file(MK1_URDF)
    from_path = bravo7.Robot.from_urdf(str(MK1), tip_link="bravo_jaws_base_link")
    from_text = bravo7.Robot.from_urdf(MK1.read_text(), tip_link="bravo_jaws_base_link")
    assert from_path == from_text
