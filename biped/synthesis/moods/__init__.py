"""The shipped mood files (one YAML file per mood); read by :mod:`biped.synthesis.mood`."""
