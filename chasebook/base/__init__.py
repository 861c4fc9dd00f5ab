"""Layer 1, the foundations every other layer stands on: the parameters (:class:`ChaseConfig`,
with the paper's values and the open choices), the argument checks and the progress bar, the
package's own exp, log, cos and sin (the same bits on every machine), the one choice between the
compiled kernels and the NumPy reference, the machine record and provenance files, the version.

Nothing here imports another layer.
"""
