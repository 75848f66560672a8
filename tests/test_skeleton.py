from biped.synthesis import skeleton


def test_21_objects_rooted_at_pelvis():
    assert len(skeleton.OBJECTS) == 21
    roots = [o for o, p in skeleton.PARENT.items() if p is None]
    assert roots == ["pelvis"]
    seen = set()
    for obj in skeleton.OBJECTS:  # parents come first
        parent = skeleton.PARENT[obj]
        assert parent is None or parent in seen
        seen.add(obj)


def test_knees_and_elbows_are_hinges_everything_else_three_axes():
    for obj in skeleton.OBJECTS:
        axes = skeleton.axes_of(obj)
        if obj.endswith("_shin") or obj.endswith("_forearm"):
            assert axes == ("x",)
        else:
            assert axes == ("x", "y", "z")
    assert len(skeleton.DOFS) == 17 * 3 + 4


def test_every_dof_has_a_limit_with_min_below_max():
    for dof in skeleton.DOFS:
        lo, hi = skeleton.JOINT_LIMITS[dof]
        assert lo < hi, dof
