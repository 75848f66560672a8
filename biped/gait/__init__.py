"""The walk on a robot: what the paper's walk becomes for a given robot and its servos.

:mod:`.tempo`: the playback speed at which a walk stays within every servo's speed limit.
"""
