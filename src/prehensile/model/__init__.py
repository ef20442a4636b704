"""The model layer: contacts, the grasp matrix (Eq. 7), stiffness, Eq. (10) and the Grasp.

Plain matrices in, no hand needed: Pinocchio, URDF and files are the hands layer's.
"""
