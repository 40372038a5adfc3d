"""Campus fleets: many rooms submitted as runs, ranked against ASHRAE 62.1 outdoor-air rates."""
