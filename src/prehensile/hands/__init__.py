"""The hands layer: URDF and MJCF hands on Pinocchio, objects, contacts, closing, carried contacts.

Modules: ``urdf`` and ``urdf_checks`` (reading, and the checks of its numbers, axes and
meshes), ``mjcf``, ``mjcf_document`` and ``mjcf_coupling`` (an MJCF hand as the URDF of the
same kinematics),
``subtree`` (the hand inside a robot: its subtree, locked joints), ``transmission``
(joints sharing an actuator), ``coupling`` (mimics, synergies, limits), ``hand``
(:class:`~prehensile.Hand`),
``jacobian`` (J of a contact set), ``loading`` (:func:`~prehensile.load_hand`),
``catalogue``, ``objects`` and ``geometry``, ``collision``, ``contact_options`` (what
contacts are found with), ``contact_detection``, ``patches`` (coal's contact patches: a pad
on a face), ``closing`` with ``marching`` (the motion) and ``sliding`` (coupled jaws on an
object that slides), ``detector``, ``contact_report``, ``hand_model`` (the protocol
detection needs of a hand) and ``carried`` (contacts carried with their links).
"""
