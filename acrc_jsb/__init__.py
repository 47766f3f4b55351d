"""acrc-jsb: retrofit a baseline autopilot with an adaptive Chebyshev element, in JSBSim.

Shin, Min and Tahk, "Retrofit Flight Control Using an Adaptive Chebyshev Function Approximator",
J. Aerosp. Eng. (the paper), flown on a JSBSim model of its blended-wing-body UAV.
"""
__version__ = "0.1.0"
