"""Files biped writes: every one whole or not at all (:mod:`.atomic`); the walk as CSV
(:mod:`.walk_csv`) and the servo commands as CSV (:mod:`.servo_csv`); their size before the
first row and the free space it needs (:mod:`.space`); a progress bar on a terminal
(:mod:`.progress`)."""
