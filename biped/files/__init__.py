"""Files biped writes: every one whole or not at all (:mod:`.atomic`); the walk as CSV
(:mod:`.walk_csv`) and the servo commands as CSV (:mod:`.servo_csv`)."""
