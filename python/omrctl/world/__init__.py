"""The world layer: what the controller acts on and how it sees it: the plant of (11)
(:mod:`.plant`), the MuJoCo robot (:mod:`.mujoco`), the sensors (:mod:`.sensors`), the
on-board estimator (:mod:`.estimation`), the actuators (:mod:`.actuators`) and the
references (:mod:`.references`).  It imports only :mod:`omrctl.core` and the bindings."""
