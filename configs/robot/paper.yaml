# The UCPR of Zhao, Zi, Qian & Zhao (paper §2, §5), in SI units.
#
# From the paper: three masts evenly spaced on a circular base (theta_i = 2*pi*(i-1)/3),
# mast height H_i = 0.66 m, point-mass end-effector m_e = 3 kg, mast mass m_c = 20 kg,
# I_theta = m_c R^2 (computed, not a parameter).
#
# NOT in the paper's text, chosen here:
#   base_radius_m = 0.5: the paper loop spans |x| <= 0.1 m, |y| <= 0.1 m. With R = 0.5 m and
#     r = 0.05 m the tension-feasible region at z = 0.2..0.3 m is the triangle of circumradius
#     ~0.45 m (inradius ~0.22 m) around the axis, so the whole loop sits in its inner half and the
#     static tensions along it stay between ~8.7 N and ~20.3 N (`make demo` report).
#   platform_radius_m = 0.05, platform_offset_m = 0.02: a 10 cm end-effector whose cable eyelets
#     sit on its top face, 2 cm above the centroid P (the paper's "thickness" h).
#   mast travel +-30 deg keeps neighbouring masts (nominally 120 deg apart) at least 60 deg apart;
#   height travel -0.2..+0.2 m around H_i.
#   cable: a 2 mm steel wire rope (EA ~ 1e5 N, breaking load ~ 2.5 kN) with a 200 N working limit.
#   winch: a geared servo drum; 0.5 m/s and 5 m/s^2 leave headroom at 16x speed (the cycloid
#     loop needs 0.265 m/s and the quintic 1.35 m/s^2 of drum there).
geometry:
  base_radius_m: 0.5
  mast_angles_rad: [0.0, 2.0943951023931953, 4.1887902047863905]
  mast_heights_m: [0.66, 0.66, 0.66]
  platform_radius_m: 0.05
  platform_offset_m: 0.02
mass:
  end_effector_mass_kg: 3.0
  mast_mass_kg: 20.0
  gravity_m_s2: 9.81
mast:
  angle_travel_rad: [-0.5235987755982988, 0.5235987755982988]
  height_travel_m: [-0.2, 0.2]
  angle_rate_max_rad_s: 0.5
  height_rate_max_m_s: 0.05
  torque_max_n_m: 200.0
  force_max_n: 1000.0
cable:
  stiffness_ea_n: 100000.0
  damping_n_s_m: 50.0
  tension_min_n: 1.0
  tension_max_n: 200.0
winch:
  rate_max_m_s: 0.5
  accel_max_m_s2: 5.0
  lag_s: 0.02
