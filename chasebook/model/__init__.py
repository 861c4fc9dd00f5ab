"""Layer 2, the function approximator.

``ngnet``
    :class:`NGnet`, the normalized Gaussian network of §2.3 (eqs. 2-8): evaluation
    (``predict``), ``gradients``, one SGD step (``sgd_step``).
``mesh``
    :class:`Mesh`, the candidate actions of the coarse-to-fine search of §3.3, and
    ``disc_grid``.
"""
