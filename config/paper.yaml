# Tofighi-Niaki, Asgharifard-Sharabiani & Ahmadian, Nonlinear Dyn. 94 (2018) 2937-2956.
# Tables 1-2 (our reading of the garbled extraction) and every numerical setting of the model.
# SI units throughout (m, kg, s, Pa, N, rad unless a key ends in _deg / _C / _rpm).
# Values not given by the paper are marked ASSUMPTION and justified in docs/ASSUMPTIONS.md.
# Frame: X horizontal, Y vertical up, gravity towards -Y (theta = 270 deg); rotation
# counter-clockwise (+X -> +Y); theta measured from +X in the rotation direction.

rotor:
  shaft:
    E: 200.0e9               # Pa, Table 1 E_s
    rho: 8000.0              # kg/m^3, Table 1 rho_s
    nu: 0.3                  # Table 1
    diameter: 0.160          # m, Table 1 D_s
    length: 1.84             # m, Table 1 L_s (journal centre to journal centre)
    n_elements: 8            # ASSUMPTION: FE mesh, even so a node sits at midspan (converged, tests)
  journal:
    diameter: 0.125          # m, Table 1 D_j
    mass: 176.4              # kg, Table 1 m_j; ASSUMPTION: lumped extra mass at each journal station
  disk:
    mass: 687.982            # kg, Table 1 m_d (a solid steel disk of ~1.18 m OD on the shaft)
    thickness: 0.08          # m, Table 1 t_d
    density: 8000.0          # kg/m^3, ASSUMPTION: same steel as the shaft (gives the OD and inertias)
  modes:
    selection: paper         # paper: rigid + first bending per plane | lowest: lowest n_per_plane | all
    n_per_plane: 2

gravity: 9.81                # m/s^2, towards -Y

bearing:                     # both TPJBs are identical (paper Fig 1)
  n_pads: 5
  pivot_angles_deg: [18.0, 90.0, 162.0, 234.0, 306.0]   # Table 1 theta_p (load between pads 4 and 5)
  pad_arc_deg: 52.0          # Table 1 Delta_p
  pivot_offset: 0.5          # Table 1 f_p (centred pivot)
  diameter: 0.125196         # m, Table 1 D_b  -> C_b = 98 um
  length: 0.050              # m, Table 1 L_b
  preload: 0.3988            # Table 1 m  -> C_p = C_b/(1-m) = 163.0 um
  pad_inertia: 0.0024        # kg m^2, Table 1 J_p (about the pivot)
  pad_thickness: 0.05176     # m, ASSUMPTION: steel pad sector whose inertia about its pivot equals J_p
  pad_shear_moment: false    # ASSUMPTION: pad moment from normal stresses only (see docs/ASSUMPTIONS.md: with
                             # the drag moment the unloaded top pad tucks onto the journal at every speed)

surface:
  model: rough               # rough: average Reynolds + asperity contact | smooth: conventional Reynolds, no contact
  sigma_journal: 0.4e-6      # m, Table 1 sigma_1 (Eq 18 subscript 1 = journal)
  sigma_pad: 0.4e-6          # m, Table 1 sigma_2
  gamma: 1.0                 # ASSUMPTION: isotropic roughness (Peklenik number) for the Patir-Cheng fits
  eta_beta_sigma: 0.05       # Table 2 eta beta' sigma* (Whitehouse & Archard)
  sigma_star_over_beta: 1.0e-3   # ASSUMPTION: sigma*/beta' (needed by Eq 16 and w_p*)
  E_prime: 222.31e9          # Pa, Table 2 E' (Eq 18)
  hardness: 493.0e6          # Pa, Table 2 H_a
  friction_coefficient: 0.1  # Table 2 f (Eq 21)
  H_contact_max: 4.0         # asperity pressure evaluated where H < 4 (F_m negligible beyond)
  H_flow_min: 0.5            # ASSUMPTION: flow/shear factor fits are evaluated at max(H, 0.5)

lubricant:
  mu_ref: 0.0396             # Pa s at T_ref, Table 2
  T_ref_C: 40.0              # Table 2
  beta_visc: 0.0319          # 1/degC, Table 2 (mu = mu_ref exp(-beta (T - T_ref)))
  rho: 860.0                 # kg/m^3, Table 2
  cp: 2000.0                 # J/(kg K), Table 2

thd:
  enabled: true
  T_supply_C: 40.0           # ASSUMPTION: supply at the viscosity reference temperature
  mixing_coefficient: 0.8    # ASSUMPTION: hot-oil carry-over lambda (ROSS default)
  h_journal: 0.0             # W/(m^2 K), ASSUMPTION: journal side adiabatic (T_J = mean film T)
  h_pad: 500.0               # W/(m^2 K), ASSUMPTION: film-to-pad convection (ROSS pad-back default)
  relaxation: 0.6            # under-relaxation of the inlet-temperature update
  tol_K: 0.1                 # convergence on max |dT|
  max_iter: 60

numerics:
  reynolds:
    n_theta: 24              # nodes per pad, circumferential (grid convergence: tests)
    n_z: 9                   # nodes across the full width (odd: one on the mid-plane)
  integrator:
    rtol: 1.0e-6
    atol_displacement: 1.0e-10   # m
    atol_tilt: 1.0e-8            # rad
    max_step_fraction: 0.02      # of a revolution
  divergence:
    max_displacement_over_Cp: 1.5   # journal beyond 1.5 C_p from the bearing centre = film collapse
    min_step: 1.0e-12               # s

simulation:
  speed_rpm: 10000.0
  unbalance: 0.0346          # kg m, at the disk (paper Sec 3.1)
  sample_rate: 10000.0       # Hz
  transient_revolutions: 200
  sampled_revolutions: 100

monitoring:                  # zone evaluation and alarms (analysis/zones.py; provenance in docs/ASSUMPTIONS.md)
  shaft_criterion: iso7919-3 # A/B, B/C, C/D = 4800, 9000, 13200 / sqrt(n) um pk-pk [cited] | user: shaft_zones_um
  rated_speed_rpm: null      # n of the formula; null: the running speed (clamped to the 1000-30000 rpm scope)
  shaft_zones_um: [80.0, 150.0, 220.0]   # um pk-pk, used when shaft_criterion is user
  housing_criterion: iso20816-3          # housing velocity table (mm/s rms) | user: housing_zones_mm_s
  housing_class: group2_rigid            # group1|group2 _ rigid|flexible (ISO 10816-3 Tables A.1/A.2)
  housing_zones_mm_s: [1.4, 2.8, 4.5]    # mm/s rms, used when housing_criterion is user
  alert_um: null             # um pk-pk; null: the B/C boundary. ASSUMPTION (docs/ASSUMPTIONS.md)
  danger_um: null            # um pk-pk; null: the C/D boundary
  alert_delay_s: 1.0         # s above the setpoint before the alarm is raised
  danger_delay_s: 1.0
  hysteresis: 0.05           # an alarm clears below (1 - hysteresis) x setpoint
  voting: 1oo2               # X/Y of a plane: 1oo2 either probe, 2oo2 both
  window_s: 0.2              # s of samples per direct pk-pk level
