"""The body model: segment inertials after Dumas et al. (2007) (``anthropometry``), segment
frames and Wahba's problem (``frames``), the URDF (``urdf``), the shipped subjects
(``subjects``) and the Pinocchio model (``load``)."""
