"""The run layer: known skills, the transfer pipeline, the in-process run and its views.

It sits above the maths (:mod:`common.envs`, :mod:`common.trajopt`, :mod:`common.embedding`,
:mod:`common.costs`) and below the services and the evaluation; it never imports the bus.
"""
