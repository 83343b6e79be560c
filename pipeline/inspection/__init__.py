"""Looking at a limb before a study: ``python -m pipeline inspect LIMB``.

What the URDF and the muscle set hold (bodies, joints, muscles), the muscles' curves over each joint's
range (:mod:`pipeline.musculoskeletal.curves`), the warnings a modeller wants before a study
(:mod:`~pipeline.inspection.checks`), their tables and figures, and the limb at a pose in meshcat.

A layer of its own, above ``studies`` and ``viewer``: it draws the limb as a study's scene does
(:func:`pipeline.studies.scenes.model_scene`), checks angles as a study does
(:mod:`pipeline.studies.inputs`) and shows the pose live with the viewer's meshcat commands
(:mod:`pipeline.viewer.meshcat_live`), and neither of those layers may import the other.
"""
