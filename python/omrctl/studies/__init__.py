"""The studies layer: measurements that run the loop many times and write a report:
the paper's reproduction (:mod:`.reproduce`), the evaluation suite (:mod:`.eval`), the
faults (:mod:`.faults`), identification (:mod:`.identify`), the estimator study
(:mod:`.estimation_study`), the MuJoCo studies (:mod:`.mujoco_study`,
:mod:`.traction_study`) and the MuJoCo speed benchmark (:mod:`.mujoco_bench`)."""
