"""Measurement-assisted alignment: the part pose from laser-tracker targets."""
