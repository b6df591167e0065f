"""The application layer: the command line (:mod:`.cli`, ``omrctl`` and ``python -m
omrctl``), ``omrctl simulate`` (:mod:`.one_run`), ``omrctl animate``
(:mod:`.animate_command`) and ``omrctl identify`` / ``omrctl plot``
(:mod:`.identify_cli`).  Nothing in the package imports it but ``omrctl.__main__``."""
