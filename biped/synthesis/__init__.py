"""The paper's walk: mood -> keyframes -> a walk cycle that can be sampled anywhere.

Tzavidas, Karpouzis & Kollias, *Parametric representation of basic human locomotion*: the
21-object skeleton (:mod:`.skeleton`), its segment lengths (:mod:`.proportions`), forward
kinematics (:mod:`.kinematics`), two-link arm inverse kinematics (:mod:`.arm_ik`), moods as
keyframe extrema (:mod:`.mood`, the shipped files in ``moods/``), the four keyframed stances and
the rules of the paper's section 4 (:mod:`.keyframes`), a mood fitted to a body other than
the human one it is written for (:mod:`.bodyfit`), interpolation (:mod:`.interp`) and the
walk with its ground and no-slip constraints (:mod:`.walk`).
"""
