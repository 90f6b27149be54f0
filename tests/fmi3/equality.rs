//! FMI 3.0 gives the numbers of FMI 2.0, bit for bit: a long closed loop of controller and
//! plant through fmi2DoStep and through fmi3DoStep; the plant's Model Exchange derivatives
//! through fmi2GetDerivatives and fmi3GetContinuousStateDerivatives; fmi3GetDirectionalDerivative
//! equals fmi2GetDirectionalDerivative; fmi3GetAdjointDerivative equals J^T seed.
//!
//! Needs `bash scripts/build_fmus.sh` first.

use crate::common;

use common::fmi3::*;
use common::rng::Rng;
use common::{assert_bitwise_equal, EventInfo, Inst, InstantiateArgs, Vr, MODEL_EXCHANGE};

const NX: usize = 9;
const STATES: [&str; NX] = [
    "x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s",
];

/// The closed loop (plant x -> controller x, controller u -> plant u) for `n` steps through
/// the 2.0 API; the outputs of both after every step, as bits.
fn loop2(n: usize) -> Vec<Vec<u64>> {
    let (c, p) = (common::controller(), common::plant());
    let ci = Inst::initialized(c, "c2", &[]);
    let pi = Inst::initialized(p, "p2", &[]);
    let h = c.step_size();
    let (co, po) = (c.output_vrs(), p.output_vrs());
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            let x = pi.real("x");
            let u = ci.real("u");
            ci.ok(ci.set_real(&[c.vr("x")], &[x]), "fmi2SetReal(x)");
            pi.ok(pi.set_real(&[p.vr("u")], &[u]), "fmi2SetReal(u)");
            ci.ok(ci.do_step(t, h), "fmi2DoStep");
            pi.ok(pi.do_step(t, h), "fmi2DoStep");
            let mut row: Vec<u64> = ci.get_real(&co).1.iter().map(|v| v.to_bits()).collect();
            row.extend(pi.get_real(&po).1.iter().map(|v| v.to_bits()));
            row
        })
        .collect()
}

/// The same loop through the 3.0 API. (Both loops get before they set at each communication
/// point, as the 3.0 Step Mode requires.)
fn loop3(n: usize) -> Vec<Vec<u64>> {
    let (c, p) = (controller3(), plant3());
    let ci = Inst3::cs_initialized(c, "c3", &[]);
    let pi = Inst3::cs_initialized(p, "p3", &[]);
    let h = c.step_size();
    let (co, po) = (c.output_vrs(), p.output_vrs());
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            let x = pi.f64("x");
            let u = ci.f64("u");
            ci.ok(ci.set_f64(&[c.vr("x")], &[x]), "fmi3SetFloat64(x)");
            pi.ok(pi.set_f64(&[p.vr("u")], &[u]), "fmi3SetFloat64(u)");
            ci.ok(ci.do_step(t, h), "fmi3DoStep");
            pi.ok(pi.do_step(t, h), "fmi3DoStep");
            let mut row: Vec<u64> = ci.get_f64(&co).1.iter().map(|v| v.to_bits()).collect();
            row.extend(pi.get_f64(&po).1.iter().map(|v| v.to_bits()));
            row
        })
        .collect()
}

#[test]
fn closed_loop_co_simulation_is_bitwise_equal_in_2_0_and_3_0() {
    let n = long(20_000);
    let (a, b) = (loop2(n), loop3(n));
    assert_bitwise_equal(&a, &b, "closed loop fmi2DoStep vs fmi3DoStep");
    // The loop really moved.
    assert_ne!(a[0], a[n - 1]);
}

/// A 2.0 Model Exchange instance of the plant in continuous-time mode.
fn me2(name: &str) -> Inst {
    let mut args = InstantiateArgs::new(common::plant(), name);
    args.fmu_type = MODEL_EXCHANGE;
    let i = Inst::try_new(common::plant(), &args).expect("fmi2 ME");
    i.init(&[]);
    let mut e = EventInfo::default();
    i.ok(
        unsafe { (i.fmu.api.new_discrete_states)(i.c, &mut e) },
        "fmi2NewDiscreteStates",
    );
    i.ok(
        unsafe { (i.fmu.api.enter_continuous_time_mode)(i.c) },
        "fmi2EnterContinuousTimeMode",
    );
    i
}

/// A 3.0 Model Exchange instance of the plant in Continuous-Time Mode.
fn me3(name: &str) -> Inst3 {
    Inst3::me_continuous_time(plant3(), name)
}

/// Random states around the nominal operation.
fn random_state(rng: &mut Rng) -> [f64; NX] {
    let base = [0.31, 0.012, 95e5, 42e5, 88e5, 61e5, 0.35, 0.6, 0.45];
    let mut x = base;
    for v in x.iter_mut() {
        *v *= 1.0 + 0.3 * rng.signed();
    }
    x
}

#[test]
fn model_exchange_derivatives_are_bitwise_equal_in_2_0_and_3_0() {
    let p = plant3();
    assert_eq!(p.nx(), NX);
    for (k, name) in STATES.iter().enumerate() {
        let _ = (k, p.vr(name));
    }
    let a = me2("me2");
    let b = me3("me3");
    let api2 = &a.fmu.api;
    let api3 = &b.fmu.api;
    let outs = p.output_vrs();
    let mut rng = Rng::new(5);
    // Independent evaluations at random (t, x, u), then an explicit Euler run in both.
    for case in 0..200 {
        let t = 0.01 * case as f64;
        let x = random_state(&mut rng);
        let u = rng.signed();
        unsafe {
            a.ok((api2.set_time)(a.c, t), "fmi2SetTime");
            b.ok((api3.set_time)(b.c, t), "fmi3SetTime");
            a.ok(
                (api2.set_continuous_states)(a.c, x.as_ptr(), NX),
                "fmi2SetContinuousStates",
            );
            b.ok(
                (api3.set_continuous_states)(b.c, x.as_ptr(), NX),
                "fmi3SetContinuousStates",
            );
        }
        a.ok(a.set_real(&[p.vr("u")], &[u]), "fmi2SetReal(u)");
        b.ok(b.set_f64(&[p.vr("u")], &[u]), "fmi3SetFloat64(u)");
        let mut d2 = [0.0; NX];
        let mut d3 = [0.0; NX];
        unsafe {
            a.ok(
                (api2.get_derivatives)(a.c, d2.as_mut_ptr(), NX),
                "fmi2GetDerivatives",
            );
            b.ok(
                (api3.get_continuous_state_derivatives)(b.c, d3.as_mut_ptr(), NX),
                "fmi3GetContinuousStateDerivatives",
            );
        }
        assert_eq!(
            d2.map(f64::to_bits),
            d3.map(f64::to_bits),
            "case {case}: derivatives at t = {t}, x = {x:?}, u = {u}"
        );
        let y2 = a.get_real(&outs).1;
        let y3 = b.get_f64(&outs).1;
        assert_eq!(
            y2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            y3.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "case {case}: outputs"
        );
    }
    let h = 1e-5;
    let mut x2 = [0.0; NX];
    let mut x3 = [0.0; NX];
    unsafe {
        a.ok(
            (api2.get_continuous_states)(a.c, x2.as_mut_ptr(), NX),
            "fmi2GetContinuousStates",
        );
        b.ok(
            (api3.get_continuous_states)(b.c, x3.as_mut_ptr(), NX),
            "fmi3GetContinuousStates",
        );
    }
    assert_eq!(x2.map(f64::to_bits), x3.map(f64::to_bits));
    a.ok(a.set_real(&[p.vr("u")], &[0.4]), "fmi2SetReal(u)");
    b.ok(b.set_f64(&[p.vr("u")], &[0.4]), "fmi3SetFloat64(u)");
    for k in 0..2000 {
        let t = 2.0 + k as f64 * h;
        let mut d2 = [0.0; NX];
        let mut d3 = [0.0; NX];
        unsafe {
            a.ok((api2.set_time)(a.c, t), "fmi2SetTime");
            b.ok((api3.set_time)(b.c, t), "fmi3SetTime");
            a.ok(
                (api2.set_continuous_states)(a.c, x2.as_ptr(), NX),
                "fmi2SetContinuousStates",
            );
            b.ok(
                (api3.set_continuous_states)(b.c, x3.as_ptr(), NX),
                "fmi3SetContinuousStates",
            );
            a.ok(
                (api2.get_derivatives)(a.c, d2.as_mut_ptr(), NX),
                "fmi2GetDerivatives",
            );
            b.ok(
                (api3.get_continuous_state_derivatives)(b.c, d3.as_mut_ptr(), NX),
                "fmi3Get...",
            );
            let (mut e, mut term) = (0, 0);
            a.ok(
                (api2.completed_integrator_step)(a.c, 1, &mut e, &mut term),
                "fmi2CompletedIntegratorStep",
            );
            let (mut e3, mut t3) = (0u8, 0u8);
            b.ok(
                (api3.completed_integrator_step)(b.c, true, &mut e3, &mut t3),
                "fmi3CompletedIntegratorStep",
            );
        }
        assert_eq!(d2.map(f64::to_bits), d3.map(f64::to_bits), "Euler step {k}");
        for j in 0..NX {
            x2[j] += h * d2[j];
            x3[j] += h * d3[j];
        }
    }
}

/// The Jacobian d(unknowns)/d(knowns) column by column with unit seeds.
fn jacobian3(i: &Inst3, unknowns: &[Vr], knowns: &[Vr]) -> Vec<Vec<f64>> {
    (0..knowns.len())
        .map(|j| {
            let mut seed = vec![0.0; knowns.len()];
            seed[j] = 1.0;
            directional3(i, unknowns, knowns, &seed)
        })
        .collect()
}

fn directional2(i: &Inst, unknowns: &[Vr], knowns: &[Vr], seed: &[f64]) -> Vec<f64> {
    let mut out = vec![f64::NAN; unknowns.len()];
    let s = unsafe {
        (i.fmu.api.get_directional_derivative)(
            i.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    i.ok(s, "fmi2GetDirectionalDerivative");
    out
}

/// One call of fmi3GetDirectionalDerivative or fmi3GetAdjointDerivative (same signature) with
/// `n_out` sensitivities, which must succeed.
fn derivative3(
    i: &Inst3,
    (g, name): (Deriv, &str),
    unknowns: &[Vr],
    knowns: &[Vr],
    seed: &[f64],
    n_out: usize,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; n_out];
    let s = unsafe {
        g(
            i.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            seed.len(),
            out.as_mut_ptr(),
            out.len(),
        )
    };
    i.ok(s, name);
    out
}

fn directional3(i: &Inst3, unknowns: &[Vr], knowns: &[Vr], seed: &[f64]) -> Vec<f64> {
    let g = (
        i.fmu.api.get_directional_derivative,
        "fmi3GetDirectionalDerivative",
    );
    derivative3(i, g, unknowns, knowns, seed, unknowns.len())
}

fn adjoint3(i: &Inst3, unknowns: &[Vr], knowns: &[Vr], seed: &[f64]) -> Vec<f64> {
    let g = (i.fmu.api.get_adjoint_derivative, "fmi3GetAdjointDerivative");
    derivative3(i, g, unknowns, knowns, seed, knowns.len())
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Check fmi3 directional == fmi2 directional (bitwise) and fmi3 adjoint == J^T seed.
fn check(i2: &Inst, i3: &Inst3, unknowns: &[Vr], knowns: &[Vr], rng: &mut Rng, what: &str) {
    for _ in 0..10 {
        let seed: Vec<f64> = knowns.iter().map(|_| rng.signed()).collect();
        assert_eq!(
            bits(&directional2(i2, unknowns, knowns, &seed)),
            bits(&directional3(i3, unknowns, knowns, &seed)),
            "{what}: fmi3GetDirectionalDerivative vs fmi2GetDirectionalDerivative, seed {seed:?}"
        );
    }
    let jac = jacobian3(i3, unknowns, knowns); // jac[j][i] = d unknown_i / d known_j
    assert!(
        jac.iter().flatten().any(|v| *v != 0.0),
        "{what}: a zero Jacobian"
    );
    // Unit seeds: the adjoint returns row i of J exactly.
    for i in 0..unknowns.len() {
        let mut w = vec![0.0; unknowns.len()];
        w[i] = 1.0;
        let a = adjoint3(i3, unknowns, knowns, &w);
        for (j, aj) in a.iter().enumerate() {
            assert!(
                *aj == jac[j][i],
                "{what}: adjoint e_{i}, known {j}: {aj} vs J = {}",
                jac[j][i]
            );
        }
    }
    // Random seeds: J^T w within rounding.
    for _ in 0..10 {
        let w: Vec<f64> = unknowns.iter().map(|_| rng.signed()).collect();
        let a = adjoint3(i3, unknowns, knowns, &w);
        for (j, aj) in a.iter().enumerate() {
            let exact: f64 = (0..unknowns.len()).map(|i| jac[j][i] * w[i]).sum();
            let scale: f64 = (0..unknowns.len()).map(|i| (jac[j][i] * w[i]).abs()).sum();
            assert!(
                (aj - exact).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE),
                "{what}: adjoint, known {j}: {aj} vs J^T w = {exact}"
            );
        }
    }
}

#[test]
fn directional_and_adjoint_derivatives_agree_with_2_0() {
    let p = plant3();
    assert!(p.provides_directional_derivatives());
    let mut rng = Rng::new(9);
    // Co-Simulation, after some steps in lockstep: outputs by inputs.
    let i2 = Inst::initialized(p.fmu2, "dd2", &[]);
    let i3 = Inst3::cs_initialized(p, "dd3", &[]);
    let r2 = i2.run(0, 500, 7);
    let r3 = i3.run(0, 500, 7);
    assert_bitwise_equal(&r2, &r3, "lockstep before the Jacobian");
    let outs = p.output_vrs();
    let ins: Vec<Vr> = p.fmu2.real_inputs().iter().map(|v| v.vr).collect();
    check(&i2, &i3, &outs, &ins, &mut rng, "CS outputs/inputs");
    // Model Exchange at a moving state: state derivatives by states and input.
    let a = me2("me2-dd");
    let b = me3("me3-dd");
    let x = random_state(&mut rng);
    unsafe {
        a.ok(
            (a.fmu.api.set_continuous_states)(a.c, x.as_ptr(), NX),
            "fmi2SetContinuousStates",
        );
        b.ok(
            (b.fmu.api.set_continuous_states)(b.c, x.as_ptr(), NX),
            "fmi3SetContinuousStates",
        );
    }
    a.ok(a.set_real(&[p.vr("u")], &[0.2]), "fmi2SetReal");
    b.ok(b.set_f64(&[p.vr("u")], &[0.2]), "fmi3SetFloat64");
    let ders: Vec<Vr> = p
        .fmu2
        .md
        .model_structure
        .derivatives
        .as_ref()
        .unwrap()
        .unknowns
        .iter()
        .map(|u| p.fmu2.md.model_variables.variables[u.index as usize - 1].value_reference)
        .collect();
    let mut knowns: Vec<Vr> = STATES.iter().map(|s| p.vr(s)).collect();
    knowns.push(p.vr("u"));
    check(&a, &b, &ders, &knowns, &mut rng, "ME derivatives/states");
}
