# --------------------------------------------------------------------------- batch

def _impulse_responses(Phi, Gamma, out_C, out_D, tol=1e-17, limit=1 << 16):
    """Impulse response of x+ = Phi x + Gamma v, z = out_C x + out_D v, until negligible."""
    rows = [out_D]
    state = Gamma.copy()
    peak = max(np.abs(out_D).max(), 1e-300)
    quiet = 0
    while len(rows) < limit:
        h = out_C @ state
        rows.append(h)
        peak = max(peak, np.abs(h).max())
        quiet = quiet + 1 if np.abs(h).max() < tol * peak and np.abs(state).max() < tol * max(
            np.abs(Gamma).max(), 1e-300) * 1e3 else 0
        if quiet >= 8:
            break
        state = Phi @ state
    return np.array(rows)  # (length, n_outputs, n_inputs)


def _kf_responses():
    I = np.eye(AD.shape[0])
    Phi = AD @ (I - L @ C)
    Gamma = np.hstack([AD @ L, BD])
    out_C = (I - L @ C)[_ESTIMATED_STATES]
    out_D = np.hstack([L[_ESTIMATED_STATES], np.zeros((len(_ESTIMATED_STATES), BD.shape[1]))])
    return _impulse_responses(Phi, Gamma, out_C, out_D)


def _efo_responses():
    n_y, order = EFO_H.shape[1], EFO_AF.shape[0]
    Phi = np.kron(np.eye(n_y), EFO_AF)
    Gamma = np.kron(np.eye(n_y), EFO_BF[:, None])
    out_C = EFO_G.reshape(EFO_G.shape[0], n_y * order)
    return _impulse_responses(Phi, Gamma, out_C, EFO_H)


_KERNEL = {}


def _kernel():
    """Impulse responses from [measured..., inputs...] to [KF, EFO] estimates
    (the KF's alone in a module without an EFO; the EKF is not linear)."""
    if not _KERNEL:
        kf = _kf_responses()
        has_efo = "efo" in OBSERVERS
        efo = _efo_responses() if has_efo else kf[:0]
        taps = max(len(kf), len(efo))
        h = np.zeros((taps, 1 + has_efo, kf.shape[2]))
        h[: len(kf), 0, :] = kf[:, 0, :]
        if has_efo:
            h[: len(efo), 1, : efo.shape[2]] = efo[:, 0, :]
        _KERNEL["h"] = h
    return _KERNEL["h"]


def _convolve(h, signals):
    """sum_i (h[:, :, i] * signals[i])[:n], by overlap-add with batched real FFTs."""
    taps, n_out, n_in = h.shape
    n = signals.shape[1]
    size = 1 << max(13, int(np.ceil(np.log2(4 * taps))))
    block = size - taps + 1          # each block's tail spills into the next one only
    n_blocks = -(-n // block)
    padded = np.zeros((n_in, n_blocks * block))
    padded[:, :n] = signals
    spectra = np.fft.rfft(padded.reshape(n_in, n_blocks, block), n=size, axis=-1)
    kernel = np.fft.rfft(h, n=size, axis=0)  # (freq, n_out, n_in)
    out = np.zeros((n_out, (n_blocks + 1) * block))
    for o in range(n_out):
        mixed = spectra[0] * kernel[:, o, 0]
        for i in range(1, n_in):
            mixed += spectra[i] * kernel[:, o, i]
        pieces = np.fft.irfft(mixed, n=size, axis=-1)  # (n_blocks, size)
        out[o, : n_blocks * block] += pieces[:, :block].ravel()
        tail = out[o, block:].reshape(n_blocks, block)
        tail[:, : size - block] += pieces[:, block:]
    return out[:, :n]
