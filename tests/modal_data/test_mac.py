"""modal_data.mac with a weight: the mass-weighted MAC is the plain MAC in Cholesky coordinates."""

import numpy as np
import pytest
import scipy.sparse as sp

from brm_kernel.errors import ModalDataError
from modal_data.mac import mac


def test_weighted_mac_is_plain_mac_of_cholesky_coordinates():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(3, 7)), rng.normal(size=(4, 7))
    l = np.tril(rng.normal(size=(7, 7))) + 4 * np.eye(7)
    w = l @ l.T
    expected = mac(a @ l, b @ l)  # aᵀ W b = (Lᵀa)ᵀ (Lᵀb)
    np.testing.assert_allclose(mac(a, b, weight=w), expected, rtol=1e-12)
    np.testing.assert_allclose(mac(a, b, weight=sp.csr_matrix(w)), expected, rtol=1e-12)
    assert not np.allclose(mac(a, b), expected)  # the weight matters
    with pytest.raises(ModalDataError, match="weight.shape"):
        mac(a, b, weight=np.eye(6))
