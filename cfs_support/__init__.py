"""Support package for the executable edition of the 1992 Caltech thesis
"An Experimental Investigation of Modeling and Optimal Control of Modified
Space Structures".

Modules map to the thesis's ideas:

* :mod:`cfs_support.lft` -- linear fractional transformations (eq. 4.1) and
  the Redheffer star product, on state space and on frequency-response data.
* :mod:`cfs_support.assembly` -- spring-damper-mass chains, modification by
  mass/stiffness/damping addition, the plate-on-beam model and the connection
  of substructures (Chapter 4).
* :mod:`cfs_support.results` -- claims, results JSON and the scorecard.
"""
__version__ = "0.1.0"
