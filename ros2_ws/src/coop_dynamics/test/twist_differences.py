"""Central differences of a collision model's pair distances along joint
motions and object twists (the tests of ``distance_derivatives``)."""
import numpy as np

from coop_dynamics.coordinates import exp_so3


def along_twists(model, Qs, X, pair, dQ, V, h: float = 1e-6):
    """(differences (N, Z), smooth (N, Z)): pair[n]'s distance at sample n
    differenced centrally along each direction z (the joints moved by dQ
    (per arm (N, n_a, Z)), the object by the twist V (N, 6, Z: linear,
    angular, world frame, at its origin)), and where it is smooth there
    and apart (the forward and backward differences agree to 1e-4)."""
    N, Z = len(X), V.shape[2]

    def moved(z, s):
        Xm = X.copy()
        Xm[:, :3, 3] += s * V[:, :3, z]
        Xm[:, :3, :3] = exp_so3(s * V[:, 3:, z]) @ X[:, :3, :3]
        return model.pair_distances([Q + s * d[:, :, z] for Q, d in zip(Qs, dQ)], Xm, pair, np.zeros(N))

    d0 = model.pair_distances(Qs, X, pair, np.zeros(N))
    out, smooth = np.empty((N, Z)), np.empty((N, Z), bool)
    for z in range(Z):
        up, down = (moved(z, h) - d0) / h, (d0 - moved(z, -h)) / h
        out[:, z] = (up + down) / 2
        smooth[:, z] = (np.abs(up - down) <= 1e-4 * np.maximum(1.0, np.abs(up))) & (d0 > 0)
    return out, smooth
