# Vehicle presets of vload_ros.
#
# Each preset names the model it parameterises (`model`: 1dof, qcm, hcm2 or hcm4), where its numbers
# come from (`source`) and the parameters in SI units:
#   masses m_* [kg], pitch inertia J [kg m^2], lengths l1 (CG to front axle) and l2 (CG to rear
#   axle) [m], stiffnesses k_* [N/m], dampings c_* [N s/m]. Gravity g [m/s^2] may be overridden
#   (default 9.80665).
# Any preset can drive the `static` model (its static wheel loads only).
# Override any value from the CLI with `--set NAME=VALUE` or from the node with parameter overrides.

paper_1dof:
  model: 1dof
  source: "Jockovic, Sarkic, Petronijevic, Models related to the moving load problems, Table 1 (1DOF, after its ref. [2])"
  params: {m_s: 236.124, c_s: 1385.4, k_s: 12394.0}

paper_qcm:
  model: qcm
  source: "Jockovic, Sarkic, Petronijevic, Models related to the moving load problems, Table 1 (2DOF QCM, after its ref. [3])"
  params: {m_s: 241.5, c_s: 300.0, k_s: 6000.0, m_u: 41.5, c_u: 1500.0, k_u: 140000.0}

paper_hcm2:
  model: hcm2
  source: "Jockovic, Sarkic, Petronijevic, Models related to the moving load problems, Table 1 (HCM 2DOF, after its ref. [5])"
  params: {m_s: 1200.0, J: 2100.0, l1: 0.847, l2: 1.513, c_f: 2500.0, k_f: 28000.0, c_r: 2000.0, k_r: 21000.0}

paper_hcm4:
  model: hcm4
  source: "Jockovic, Sarkic, Petronijevic, Models related to the moving load problems, Table 1 (HCM 4DOF, after its ref. [5])"
  params:
    m_s: 1200.0
    J: 2100.0
    l1: 0.847
    l2: 1.513
    c_f: 2500.0
    k_f: 28000.0
    c_r: 2000.0
    k_r: 21000.0
    m_1: 62.2
    c_1: 700.0
    k_1: 134000.0
    m_2: 60.0
    c_2: 700.0
    k_2: 134000.0

golden_car:
  model: qcm
  source: >-
    ASTM E1926-08 (IRI) / Sayers, Gillespie, Paterson, World Bank Technical Paper 46 (1986), reference
    quarter car ("Golden Car") normalised by the sprung mass: k_s/m_s = 63.3 s^-2, c_s/m_s = 6.0 s^-1,
    k_t/m_s = 653 s^-2, m_u/m_s = 0.15, no tyre damping. The absolute scale m_s = 250 kg is our choice
    (the IRI does not depend on it; the loads scale with it).
  params: {m_s: 250.0, c_s: 1500.0, k_s: 15825.0, m_u: 37.5, c_u: 0.0, k_u: 163250.0}

truck_2axle:
  model: hcm4
  source: >-
    Two-axle rigid truck, laden, pitch-plane model. Values are representative of the two-axle truck
    models in Cebon, Handbook of Vehicle-Road Interaction (Swets & Zeitlinger, 1999), ch. 5-6:
    static axle loads 6.7 t front / 11.1 t rear, steel leaf suspension, body bounce ~ 1.5-2 Hz and axle
    hop ~ 10-12 Hz. They are a documented engineering estimate, not one measured vehicle: replace
    them with your vehicle's data for quantitative studies.
  params:
    m_s: 16000.0
    J: 60000.0
    l1: 3.0
    l2: 1.8
    c_f: 20000.0
    k_f: 1.0e6
    c_r: 35000.0
    k_r: 2.0e6
    m_1: 700.0
    c_1: 2000.0
    k_1: 1.75e6
    m_2: 1100.0
    c_2: 4000.0
    k_2: 3.5e6
