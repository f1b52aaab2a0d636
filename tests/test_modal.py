"""Tests of cfs_support.modal: the modal model of eqs. 3.1 / 5.1 / 5.2."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cfs_support.modal import ModalModel, actuator_factor, modal_factor, modal_factor_on_grid, modal_sum


def _random_model(seed, M=3, ny=2, nu=3, form="inertance", actuators=True):
    rng = np.random.default_rng(seed)
    kw = {}
    if actuators:
        kw = dict(actuator_inputs=(0, 2), actuator_gain=[2.0, 0.5], actuator_poles=[[3.0, 8.0], [2 + 1j, 2 - 1j]])
    return ModalModel(
        f=np.sort(rng.uniform(1, 10, M)),
        zeta=rng.uniform(0.005, 0.05, M),
        c=rng.normal(size=(ny, M)),
        b=rng.normal(size=(M, nu)),
        residual=rng.normal(size=(ny, nu)) if form == "inertance" else None,
        form=form,
        **kw,
    )


W = np.linspace(0.1, 15, 200)


@pytest.mark.parametrize("form", ["inertance", "mobility", "receptance"])
@pytest.mark.parametrize("actuators", [False, True])
def test_statespace_matches_frd(form, actuators):
    model = _random_model(1, form=form, actuators=actuators)
    sys = model.to_statespace()
    assert sys.nstates == model.n_states
    H_ss = np.moveaxis(np.asarray(sys(1j * W)), -1, 0)
    H = model.frd(W)
    assert np.max(np.abs(H_ss - H)) <= 1e-10 * np.max(np.abs(H))


def test_statespace_poles_are_modal_poles():
    model = _random_model(2, actuators=False)
    eig = np.sort_complex(np.linalg.eigvals(model.to_statespace().A))
    assert np.allclose(eig, np.sort_complex(model.poles()), rtol=1e-12)
    # |pole| = f and -Re/|pole| = zeta
    p = model.poles()[: model.n_modes]
    assert np.allclose(np.abs(p), model.f)
    assert np.allclose(-p.real / np.abs(p), model.zeta)


def test_frd_direct_formula_eq_3_1():
    model = _random_model(3, actuators=False)
    w = 4.2
    T = np.zeros((model.ny, model.nu), complex)
    for m in range(model.n_modes):
        f, z = model.f[m], model.zeta[m]
        T += np.outer(model.c[:, m], model.b[m]) * (-w**2) / ((f**2 - w**2) + 2j * f * z * w)
    T += model.residual
    assert np.allclose(model.frd([w])[0], T, rtol=1e-13)


def test_forms_are_related_by_jw():
    inert = _random_model(4, actuators=False)
    inert = ModalModel(f=inert.f, zeta=inert.zeta, c=inert.c, b=inert.b)  # no residual
    mob = ModalModel(f=inert.f, zeta=inert.zeta, c=inert.c, b=inert.b, form="mobility")
    rec = ModalModel(f=inert.f, zeta=inert.zeta, c=inert.c, b=inert.b, form="receptance")
    jw = 1j * W[:, None, None]
    assert np.allclose(rec.frd(W) * jw, mob.frd(W), rtol=1e-12)
    assert np.allclose(mob.frd(W) * jw, inert.frd(W), rtol=1e-12)


def test_actuator_factor_only_on_its_columns():
    model = _random_model(5)
    plain = ModalModel(f=model.f, zeta=model.zeta, c=model.c, b=model.b, residual=model.residual)
    H, H0 = model.frd(W), plain.frd(W)
    assert np.allclose(H[:, :, 1], H0[:, :, 1])
    A0 = actuator_factor(W, 2.0, (3.0, 8.0))
    assert np.allclose(H[:, :, 0], H0[:, :, 0] * A0[:, None])
    # eq. 5.2 at one frequency, written out
    w = 2.0
    assert np.isclose(actuator_factor([w], 2.0, (3.0, 8.0))[0], 2.0 * (-w**2) / ((1j * w + 3) * (1j * w + 8)))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), log_alpha=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
       signs=st.lists(st.sampled_from([-1.0, 1.0]), min_size=3, max_size=3))
def test_modal_weight_scaling_leaves_frd_invariant(seed, log_alpha, signs):
    """5.3.1: (alpha c)(b / alpha) = c b for every mode."""
    model = _random_model(seed)
    alpha = np.asarray(signs) * np.exp(log_alpha)
    scaled = model.scale_modal_weights(alpha)
    assert np.allclose(scaled.c, model.c * alpha)
    assert np.allclose(scaled.frd(W), model.frd(W), rtol=1e-12, atol=1e-12 * np.max(np.abs(model.frd(W))))


def test_normalized_gauge():
    model = _random_model(6)
    norm, alpha = model.normalized(input=1)
    assert np.allclose(norm.b[:, 1], 1.0)
    assert np.allclose(norm.frd(W), model.frd(W))
    norm2, _ = model.normalized(output=0)
    assert np.allclose(norm2.c[0], 1.0)
    bal = model.balanced()
    assert np.allclose(np.linalg.norm(bal.c, axis=0), np.linalg.norm(bal.b, axis=1))
    assert np.allclose(bal.frd(W), model.frd(W))


def test_select_and_sorted():
    model = _random_model(7)
    sub = model.select(outputs=[1], inputs=[2, 1])
    assert np.allclose(sub.frd(W)[:, 0, :], model.frd(W)[:, 1, [2, 1]])
    rev = model.select(modes=[2, 1, 0]).sorted()
    assert np.allclose(rev.f, model.f) and np.allclose(rev.frd(W), model.frd(W))
    contrib = model.mode_contributions(W).sum(axis=0) + model.residual * model.actuator_factors(W)[:, None, :]
    assert np.allclose(contrib, model.frd(W))


def test_modal_factor_q():
    Q = modal_factor([1.0, 2.0], [2.0], [0.1])
    assert np.isclose(Q[1, 0], -4.0 / (2j * 2 * 0.1 * 2))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(f=[1.0, 2.0], zeta=[0.01], c=np.ones((2, 2)), b=np.ones((2, 1))), "same length"),
        (dict(f=[-1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 1))), "positive"),
        (dict(f=[1.0], zeta=[np.nan], c=np.ones((1, 1)), b=np.ones((1, 1))), "NaN"),
        (dict(f=[1.0, 2.0], zeta=[0.01, 0.01], c=np.ones((2, 3)), b=np.ones((2, 1))), "c has 3 columns"),
        (dict(f=[1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 1)), residual=np.ones((1, 1)),
              form="receptance"), "residual"),
        (dict(f=[1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 1)), form="velocity"), "form must be"),
        (dict(f=[1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 2)), actuator_inputs=(3,),
              actuator_poles=[[1, 2]]), "actuator_inputs"),
        (dict(f=[1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 2)), actuator_inputs=(1,)), "actuator_poles"),
        (dict(f=[1.0], zeta=[0.01], c=np.ones((1, 1)), b=np.ones((1, 2)), actuator_inputs=(1,),
              actuator_poles=[[1 + 1j, 2]]), "conjugate"),
    ],
)
def test_bad_model_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ModalModel(**kwargs)


def test_bad_evaluation_input():
    model = _random_model(8)
    with pytest.raises(ValueError, match="strictly increasing"):
        model.frd([1.0, 3.0, 2.0])
    with pytest.raises(ValueError, match="NaN"):
        model.frd([1.0, np.nan])
    with pytest.raises(ValueError, match="one modal weight per mode"):
        model.scale_modal_weights([1.0, 2.0])
    with pytest.raises(ValueError, match="non-zero"):
        model.scale_modal_weights([1.0, 0.0, 2.0])


def test_dict_roundtrip_json():
    import json

    model = _random_model(9)
    back = ModalModel.from_dict(json.loads(json.dumps(model.to_dict())))
    assert np.allclose(back.frd(W), model.frd(W), rtol=1e-15)
    assert back.actuator_inputs == model.actuator_inputs


def test_synthesised_attachment_model_columns():
    """Column 0 is the drive input as identified; column 1 has b = alpha * c_attach and no residual (5.4)."""
    from cfs_support.modal import synthesised_attachment_model
    base = _random_model(7, M=3, ny=2, nu=3, actuators=False)
    alpha = np.array([0.4, -1.2, 0.8])
    att = synthesised_attachment_model(base, alpha, drive_input=2, attach_output=1)
    assert att.b.shape == (3, 2) and att.c.shape == (2, 3)
    H, Hb = att.frd(W), base.frd(W)
    assert np.allclose(H[:, :, 0], Hb[:, :, 2], rtol=1e-12, atol=1e-12)
    # attachment column from eq. 3.1 directly: sum_m c_i alpha_m c_att,m (-w^2) / (f^2 - w^2 + 2j f z w)
    den = base.f ** 2 - W[:, None] ** 2 + 2j * base.f * base.zeta * W[:, None]
    direct = (-W[:, None] ** 2 / den * (alpha * base.c[1])) @ base.c.T
    assert np.allclose(H[:, :, 1], direct, rtol=1e-10, atol=1e-12)
    r = np.array([0.1, -0.2])
    att_r = synthesised_attachment_model(base, alpha, drive_residual=r)
    assert np.array_equal(att_r.residual, np.column_stack([r, np.zeros(2)]))
    with pytest.raises(ValueError, match="alpha must hold one finite modal weight per mode"):
        synthesised_attachment_model(base, alpha[:2])
    with pytest.raises(ValueError, match="attach_output must be an output index"):
        synthesised_attachment_model(base, alpha, attach_output=2)
    with pytest.raises(ValueError, match="drive_residual must hold 2"):
        synthesised_attachment_model(base, alpha, drive_residual=[1.0])
    with pytest.raises(TypeError, match="base must be a ModalModel"):
        synthesised_attachment_model(None, alpha)


def _mdk_accelerance(M, D, K, w):
    """Independent: direct inversion of -w^2 (K - w^2 M + j w D)^-1 per frequency."""
    return np.stack([-(x ** 2) * np.linalg.inv(K - x ** 2 * M + 1j * x * D) for x in w])


def test_real_mode_model_is_exact_for_proportional_damping():
    """D = 0.01 M + 0.002 K: the real modes diagonalise D, so eq. 5.1 is exact (to round-off of the
    3x3 eigenproblem, ~1e-12 of the peak)."""
    from cfs_support.modal import classical_damping_matrix, real_mode_model

    M = np.diag([1.0, 2.0, 0.5])
    K = np.array([[5.0, -2.0, 0.0], [-2.0, 3.0, -1.0], [0.0, -1.0, 1.0]])
    D = 0.01 * M + 0.002 * K
    w = np.linspace(0.1, 5.0, 300)
    m = real_mode_model(M, D, K)
    H = _mdk_accelerance(M, D, K, w)
    assert m.n_modes == 3 and np.all(np.diff(m.f) > 0)
    assert np.max(np.abs(m.frd(w) - H)) < 1e-10 * np.max(np.abs(H))
    assert np.allclose(classical_damping_matrix(M, D, K), D, atol=1e-12)
    # mass-normalised shapes: Phi^T M Phi = I
    assert np.allclose(m.c.T @ M @ m.c, np.eye(3), atol=1e-12)


def test_real_mode_model_of_non_proportional_damping_is_the_classical_structure():
    """Non-proportional D: the real-mode model equals the structure with the classical damping
    matrix M Phi diag(Phi^T D Phi) Phi^T M (an independent M, D, K evaluation)."""
    from cfs_support.modal import classical_damping_matrix, real_mode_model

    M = np.diag([1.0, 2.0])
    K = np.array([[4.0, -3.0], [-3.0, 3.0]])
    D = np.array([[0.003, -0.002], [-0.002, 0.002]])
    w = np.linspace(0.1, 4.0, 200)
    Dc = classical_damping_matrix(M, D, K)
    H = _mdk_accelerance(M, Dc, K, w)
    assert np.max(np.abs(real_mode_model(M, D, K).frd(w) - H)) < 1e-10 * np.max(np.abs(H))
    assert not np.allclose(Dc, D)                     # the off-diagonal modal terms were dropped


def test_real_mode_model_bad_input():
    from cfs_support.modal import real_mode_model

    M, K = np.eye(2), np.array([[2.0, -1.0], [-1.0, 1.0]])
    with pytest.raises(ValueError, match="symmetric"):
        real_mode_model(M, np.zeros((2, 2)), np.array([[2.0, -1.0], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="rigid-body"):
        real_mode_model(M, np.zeros((2, 2)), np.array([[1.0, -1.0], [-1.0, 1.0]]))
    with pytest.raises(ValueError, match="positive definite"):
        real_mode_model(np.diag([1.0, -1.0]), np.zeros((2, 2)), K)
    with pytest.raises(ValueError, match="D has 3 rows"):
        real_mode_model(M, np.zeros((3, 3)), K)
    with pytest.raises(ValueError, match="NaN"):
        real_mode_model(M, np.full((2, 2), np.nan), K)


def test_with_actuator_input_adds_an_unexcited_actuator_column():
    from cfs_support.modal import with_actuator_input

    w = np.linspace(1.0, 10.0, 30)
    m = ModalModel(f=[2.0, 5.0], zeta=[0.01, 0.02], c=[[1.0, 0.5], [0.3, -1.0]], b=[[1.0], [0.5]],
                   residual=[[0.01], [0.02]])
    m2 = with_actuator_input(m, (60.0, 120.0))
    assert (m2.ny, m2.nu) == (2, 2) and m2.actuator_inputs == (1,)
    # the existing column is unchanged; the new one has no modal weights and no residual
    assert np.array_equal(m2.frd(w)[:, :, :1], m.frd(w))
    assert np.all(m2.frd(w)[:, :, 1] == 0)
    assert np.allclose(np.sort(np.real(m2.actuator_poles[0])), [60.0, 120.0])
    # once excited, the new column carries the actuator factor of eq. 5.2
    m2.b[:, 1] = 1.0
    expected = (modal_factor(w, m2.f, m2.zeta) @ m2.c.T) * actuator_factor(w, 1.0, (60.0, 120.0))[:, None]
    assert np.allclose(m2.frd(w)[:, :, 1], expected, rtol=1e-12)
    m3 = with_actuator_input(m2, (80.0, 90.0), gain=2.0)
    assert m3.actuator_inputs == (1, 2) and np.allclose(m3.actuator_gain, [1.0, 2.0])
    with pytest.raises(ValueError, match="two poles"):
        with_actuator_input(m, (1.0, 2.0, 3.0))
    with pytest.raises(TypeError):
        with_actuator_input("model", (1.0, 2.0))


def test_residue_norms_are_gauge_free():
    from cfs_support.modal import residue_norms

    m = ModalModel(f=[2.0, 5.0], zeta=[0.01, 0.02], c=[[3.0, 0.0], [4.0, 1.0], [1.0, 1.0]],
                   b=[[1.0, 2.0], [0.5, -3.0]])
    r = residue_norms(m, [0, 1], 1)
    assert np.allclose(r, [5.0 * 2.0, 1.0 * 3.0])
    # rescaling c by s_m and b by 1/s_m (5.3.1) leaves them unchanged
    s = np.array([2.0, -0.25])
    m2 = ModalModel(f=m.f, zeta=m.zeta, c=m.c * s, b=m.b / s[:, None])
    assert np.allclose(residue_norms(m2, [0, 1], 1), r, rtol=1e-14)
    with pytest.raises(ValueError, match="outputs"):
        residue_norms(m, [3], 0)
    with pytest.raises(ValueError, match="input"):
        residue_norms(m, [0], 2)


def test_undamped_frequencies_and_complex_mode_shapes_of_a_chain():
    from cfs_support.assembly import chain_mdk
    from cfs_support.modal import complex_mode_shapes, undamped_frequencies

    # two equal masses and springs, grounded chain: omega^2 = (3 -+ sqrt(5))/2
    M, D, K = chain_mdk((1.0, 1.0), (0.0, 0.0), (1.0, 1.0))
    om = undamped_frequencies(M, K)
    assert np.allclose(om, np.sqrt([(3 - np.sqrt(5)) / 2, (3 + np.sqrt(5)) / 2]), rtol=1e-14)
    # undamped: poles j*omega, real shapes scaled to 1 at their largest entry
    lam, V = complex_mode_shapes(M, D, K)
    order = np.argsort(lam.imag)
    assert np.allclose(lam.imag[order], om, rtol=1e-12) and np.allclose(lam.real, 0, atol=1e-12)
    assert np.allclose(np.max(np.abs(V), axis=0), 1.0) and np.max(np.abs(V.imag)) < 1e-12
    # proportional damping D = 0.01 K keeps the shapes real; non-proportional damping does not
    _, Vp = complex_mode_shapes(M, 0.01 * K, K)
    assert np.max(np.abs(Vp.imag)) < 1e-12
    _, Vn = complex_mode_shapes(M, np.diag([0.05, 0.0]), K)
    assert np.max(np.abs(Vn.imag)) > 1e-4
    with pytest.raises(ValueError, match="M must be square"):
        undamped_frequencies(np.ones((2, 3)), K)
    with pytest.raises(ValueError, match="invertible"):
        complex_mode_shapes(np.zeros((2, 2)), D, K)


def test_modal_factor_on_grid_and_modal_sum_against_the_explicit_sum():
    """modal_factor_on_grid(w, form)(f, zeta) is modal_factor (bitwise: the same function) and both match
    the scalar formula of eq. 3.1 term by term (Python complex arithmetic, independent; one rounding per
    operation, so a few ulps); modal_sum matches the explicit triple loop of eq. 3.1 to round-off of the
    M-term sum, and is bitwise numpy's einsum with optimize=True (the same matmul in the same order)."""
    rng = np.random.default_rng(3)
    w = np.sort(rng.uniform(0.5, 60.0, 37))
    f, z = rng.uniform(2.0, 50.0, 5), rng.uniform(1e-3, 0.3, 5)
    num = {"inertance": lambda x: -x * x, "mobility": lambda x: 1j * x, "receptance": lambda x: 1.0}
    for form in ("inertance", "mobility", "receptance"):
        Q = modal_factor_on_grid(w, form)(f, z)
        assert np.array_equal(Q, modal_factor(w, f, z, form))
        ref = np.array([[num[form](wk) / ((fm * fm - wk * wk) + 2j * fm * zm * wk) for fm, zm in zip(f, z)]
                        for wk in w])
        assert np.allclose(Q, ref, rtol=1e-13, atol=0)
    Q = modal_factor(w, f, z)
    for ny, nu in ((1, 1), (3, 2), (6, 6), (6, 1)):
        c, b = rng.normal(size=(ny, 5)), rng.normal(size=(5, nu))
        S = modal_sum(Q, c, b)
        loop = np.zeros((w.size, ny, nu), complex)
        for k in range(w.size):
            for i in range(ny):
                for j in range(nu):
                    loop[k, i, j] = sum(Q[k, m] * c[i, m] * b[m, j] for m in range(5))
        scale = np.abs(Q) @ np.abs(c.T[:, :, None] * b[:, None, :]).reshape(5, -1)
        assert np.all(np.abs(S - loop).reshape(w.size, -1) <= 1e-14 * scale)
        assert np.array_equal(S, np.einsum("km,im,mj->kij", Q, c, b, optimize=True))
        assert np.array_equal(modal_sum(Q, c.T.copy().T, b.T.copy().T), S)  # layout of c, b does not matter
