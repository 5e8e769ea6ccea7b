"""Dynamics of the body on Pinocchio: the kinematics and contact-free RNEA of a motion
(``stride_kinematics``), inverse dynamics with ground reactions (``inverse``), what drives
the joints (``drives``), the contact of a simulation step (``contact_step``), forward
dynamics and fixed-step simulation (``forward``, ``integrators``, ``results``), and many
rollouts at once (``batch``)."""
