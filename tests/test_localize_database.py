"""Database builders from the stage tables (landmarks, regions, points, class members)."""

import numpy as np
import pyarrow as pa

from landmarkdb.features import DESCRIPTOR_SIZE
from landmarkdb.landmarks import build
from landmarkdb.landmarks import LANDMARKS_SCHEMA
from landmarkdb.localize import full_database, image_poses, region_database, subset, visibility_rows, with_seen
from landmarkdb.regions import REGIONS_SCHEMA

# class -> member images; class 14 has no 3-D point
MEMBERS = {10: ["p0_a", "p0_b", "p1_a"], 11: ["p0_a", "p1_b"], 12: ["p1_a", "p2_a", "p2_b"],
           13: ["p1_b", "p2_b"], 14: ["p0_b", "p1_a"]}


def _members(rng):
    rows = [(img, int(img[1]), c) for c, imgs in MEMBERS.items() for img in imgs]
    desc = rng.integers(0, 255, (len(rows), DESCRIPTOR_SIZE), dtype=np.uint8)
    return pa.table({
        "image": [r[0] for r in rows], "pose": pa.array([r[1] for r in rows], pa.int32()),
        "class": pa.array([r[2] for r in rows], pa.int32()),
        "x": pa.array(rng.uniform(0, 640, len(rows)), pa.float32()),
        "y": pa.array(rng.uniform(0, 480, len(rows)), pa.float32()),
        "descriptor": pa.FixedSizeListArray.from_arrays(pa.array(desc.ravel(), pa.uint8()), DESCRIPTOR_SIZE),
    })


def _points():
    cls = [13, 10, 12, 11]  # unsorted on purpose
    return pa.table({"class": pa.array(cls, pa.int32()), "X": [float(c) for c in cls], "Y": [0.0] * 4,
                     "Z": [1.0] * 4, "members_used": pa.array([2] * 4, pa.int32()),
                     "reprojection_error_px": [0.5] * 4})


def _regions():
    return pa.table({"region": pa.array([5, 5, 7, 7], pa.int32()), "pose": pa.array([0, 1, 1, 2], pa.int32()),
                     "features": [[10, 11, 14], [10, 11, 14], [12, 13], [12, 13]]}, schema=REGIONS_SCHEMA)


def _poses():
    """The dataset's poses table: pose p at (p, 0), image *_a facing 0 deg, *_b 180 deg."""
    images = sorted({i for imgs in MEMBERS.values() for i in imgs})
    pose = [int(i[1]) for i in images]
    return pa.table({"image": images, "pose": pa.array(pose, pa.int32()), "grid_i": pa.array(pose, pa.int32()),
                     "grid_j": pa.array([0] * len(pose), pa.int32()), "x": [float(p) for p in pose],
                     "y": [0.0] * len(pose), "yaw_deg": [0.0 if i.endswith("a") else 180.0 for i in images]})


def _fitted():
    images = sorted({i for imgs in MEMBERS.values() for i in imgs})
    n = len(images)
    cols = {"image": images, "qw_cam_from_world": [1.0] * n}
    cols |= {c: [0.0] * n for c in ("qx_cam_from_world", "qy_cam_from_world", "qz_cam_from_world",
                                     "center_y", "center_z")}
    cols["center_x"] = [float(i[1]) for i in images]
    cols["registered"] = [True] * n
    return pa.table(cols)


def test_region_database_from_the_stage_tables():
    rng = np.random.default_rng(0)
    members = _members(rng)
    landmarks = build(_regions(), members, {0: (0.0, 0.0), 1: (1.0, 0.0), 2: (2.0, 0.0)}, _fitted())
    db = region_database(landmarks, _regions(), _points(), members, _poses())
    assert db.point_id.tolist() == [10, 11, 12, 13]
    np.testing.assert_array_equal(db.xyz[:, 0], [10, 11, 12, 13])
    reg = db.regions
    assert len(reg) == 2 and reg.size.tolist() == [3, 2]  # class 14 counted, but has no point
    assert [r.tolist() for r in reg.points] == [[0, 1], [2, 3]]
    assert [p.tolist() for p in reg.poses] == [[0, 1], [1, 2]]
    assert [n.tolist() for n in reg.neighbours] == [[1], [0]]  # they share pose 1
    assert reg.node_xy[:, 0].tolist() == [0.0, 1.0, 2.0] and np.isnan(reg.node_yaw).all()
    assert reg.holding(0.2, 0.0) == 0 and reg.holding(1.9, 0.1) == 1
    # one representative descriptor per point, taken from the landmarks' own choice
    assert db.n_descriptors == 4 and db.descriptor_point.tolist() == [0, 1, 2, 3]
    lm_desc = {int(f): np.asarray(d, np.float32) for f, d in
               zip(landmarks.column("feature").to_pylist(), landmarks.column("descriptor").to_pylist())}
    for row, c in enumerate(db.point_id):
        np.testing.assert_array_equal(db.descriptors[row], lm_desc[int(c)])
    # model views: pixels of the region's landmarks, NaN where the view does not see one
    for views, rows in zip(reg.views, reg.points):
        assert 1 <= len(views) <= 2
        for v in views:
            assert v.xy.shape == (len(rows), 2)
            seen = {c for c, imgs in MEMBERS.items() if v.image in imgs}
            assert [bool(np.isfinite(v.xy[i, 0])) for i in range(len(rows))] == \
                [int(c) in seen for c in db.point_id[rows]]


def test_full_database_keeps_every_members_descriptor_with_its_image():
    rng = np.random.default_rng(1)
    members = _members(rng)
    db = full_database(_points(), members)
    n_members = sum(len(MEMBERS[c]) for c in (10, 11, 12, 13))
    assert db.n_points == 4 and db.n_descriptors == n_members
    member_desc = np.asarray(members.column("descriptor").combine_chunks().flatten()).reshape(-1, 128)
    member_cls = np.asarray(members.column("class"))
    member_img = members.column("image").to_pylist()
    for d, p, i in zip(db.descriptors, db.descriptor_point, db.descriptor_image):
        hit = (member_cls == db.point_id[p]) & (np.array(member_img) == db.images[i])
        assert np.flatnonzero(hit).size == 1
        np.testing.assert_array_equal(member_desc[hit][0], d)
    poses = pa.table({"image": list(db.images), "x": [1.0] * len(db.images), "y": [2.0] * len(db.images),
                      "yaw_deg": [float(ord(n[-1])) for n in db.images]})
    ip = image_poses(db, poses)
    assert ip.yaw_deg.tolist() == [float(ord(n[-1])) for n in db.images]

    small = subset(db, np.array([11, 13]), "two")
    assert small.point_id.tolist() == [11, 13] and small.regions is None
    assert small.n_descriptors == len(MEMBERS[11]) + len(MEMBERS[13])
    np.testing.assert_array_equal(small.point_id[small.descriptor_point],
                                  np.repeat([11, 13], [len(MEMBERS[11]), len(MEMBERS[13])]))
    np.testing.assert_array_equal(small.xyz[:, 0], [11, 13])

    pose, cls = visibility_rows(members, db)
    assert sorted(zip(pose.tolist(), cls.tolist())) == sorted(
        {(int(i[1]), c) for c in (10, 11, 12, 13) for i in MEMBERS[c]})


def test_view_level_regions_have_images_as_nodes():
    rng = np.random.default_rng(2)
    members = _members(rng)
    views = pa.table({"region": pa.array([0, 0, 1, 1], pa.int32()), "pose": pa.array([0, 1, 1, 2], pa.int32()),
                      "image": ["p0_a", "p1_a", "p1_b", "p2_b"],
                      "features": [[10, 12], [10, 12], [13, 11], [13, 11]]})
    db = region_database(LANDMARKS_SCHEMA.empty_table(), views, _points(), members, _poses())
    reg = db.regions
    assert [p.tolist() for p in reg.poses] == [[0, 1], [1, 2]]
    assert reg.neighbours[0].tolist() == [] and reg.neighbours[1].tolist() == []  # no shared image
    assert reg.holding(1.0, 0.0, 10.0) == 0 and reg.holding(1.0, 0.0, 170.0) == 1  # heading decides
    node, cls = visibility_rows(members, db, "views")
    images = sorted({i for imgs in MEMBERS.values() for i in imgs})
    assert sorted(zip(node.tolist(), cls.tolist())) == sorted(
        {(images.index(i), c) for c in (10, 11, 12, 13) for i in MEMBERS[c]})


def test_seen_finds_the_points_of_nearby_poses():
    members = _members(np.random.default_rng(3))
    db = with_seen(full_database(_points(), members), members, _poses())
    assert db.seen.points_near(0.0, 0.0, 0.5).tolist() == [0, 1]  # pose 0 sees classes 10, 11
    assert db.seen.points_near(2.0, 0.0, 1.1).tolist() == [0, 1, 2, 3]  # poses 1 and 2
    small = subset(db, np.array([12, 13]), "two")
    assert small.seen.points_near(0.0, 0.0, 0.5).tolist() == []
    assert small.seen.points_near(2.0, 0.0, 0.5).tolist() == [0, 1]
