"""The control stage: hub torques designed for a manoeuvre.

Optimal, robust and minimum-time slews with the input-shaping baselines
(:mod:`symbeam.control.optimize`) and feedback laws on a linearisation
(:mod:`~symbeam.control.feedback`).
"""
