"""The frames of the project, defined once: their ids (``header.frame_id``) and meaning.

- ``inertial`` (I): fixed. By default its +z axis points from the sail to the sun (the
  paper's OZ1: the attitude in which the sail faces the sun squarely).
- ``body`` (B): fixed in the spinning hub + film. z_B is the symmetry (spin) axis and the
  film normal on the sunlit side; x_B, y_B lie in the undeflected film plane.
- ``despun`` (N): z_N = z_B, but N does not take part in the spin: its angular velocity
  has no component along z_N (zero twist, the Resal frame of an axisymmetric body). B is
  N rotated about z_N by the spin phase.

Azimuths are measured in the film plane from x towards y. Quaternions are
``[x, y, z, w]`` (scalar last, as geometry_msgs) and named ``q_a_to_b``
(:mod:`sail_core.attitude`); ``q_despun_to_inertial`` is the attitude of N in I.
"""

INERTIAL = "inertial"
DESPUN = "despun"
BODY = "body"

FRAMES = (INERTIAL, DESPUN, BODY)
