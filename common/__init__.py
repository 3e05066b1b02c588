"""The library under the services, by layer (docs/architecture.md): the maths (``envs``,
``trajopt``, ``embedding``, ``costs``, ``trajectory``), the bus (``bus``: the wire schema and
Zenoh), the run layer (``run``: skills, pipeline, in-process run, views) on the maths, and the
evaluation (``evaluation``) on the run layer."""
