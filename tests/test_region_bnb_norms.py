"""The branch and bound's spectral norms (``||X^{-1} J_i||``): closed form (n <= 2) and Hermitian eigenvalues
(n >= 3) against the largest singular value of LAPACK's SVD (an independent factorization)."""

from __future__ import annotations

import numpy as np
import pytest

from synth.verify._region_bnb import spectral_norms


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("scale", [1e-8, 1.0, 1e8])
def test_spectral_norms_are_the_largest_singular_values(n, scale):
    rng = np.random.default_rng(n)
    A = (rng.standard_normal((400, 3, n, n)) + 1j * rng.standard_normal((400, 3, n, n))) * scale
    A[:20, 0] = np.eye(n) * scale            # equal singular values
    A[20:40, 1] = A[20:40, 1].real           # real matrices
    A[40:60, 2, :, 0] = 0.0                  # singular matrices
    want = np.linalg.svd(A, compute_uv=False)[..., 0]
    got = spectral_norms(A)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)
