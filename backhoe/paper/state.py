"""The state of Table I of Patel & Prajapati (2014) and the torques the paper publishes for it."""

# The state of Table I, swing first (at rest): rad, rad/s, rad/s².
PAPER_Q = (0.0, 0.2618, 5.1569, 6.2832)
PAPER_V = (0.0, 0.3156, 0.2402, 0.3442)
PAPER_A = (0.0, 0.0223, -0.0552, -0.1543)
# Published torques of joints 2-4 at that state (section IX), N·m.
PUBLISHED_TAU = {"lagrange_euler": (-10518.0, -5346.0, -3788.0),
                 "koivo_newton_euler": (-9578.5, -4980.3, -3698.6)}
