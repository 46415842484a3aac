import sys, numpy as np
d=sys.argv[1]
t=np.genfromtxt(f'{d}/trace.csv',delimiter=',',names=True)
c=np.loadtxt(f'{d}/clear.csv',delimiter=',')
T=t['time_s']
for ts in np.arange(float(sys.argv[2]) if len(sys.argv)>2 else 1.0, T.max(), 0.1):
    m=(T>=ts)&(T<ts+0.1); r=t[m]
    i=int(round(ts/0.001))
    cl = c[i:i+100,1].min()*1000 if i<len(c) else -1
    print(f"{ts:.1f} tilt {r['torso_tilt_rad'].max():.3f} ftilt {r['foot_tilt_rad'].max():.3f} tq {abs(r['torque_cmd_x_Nm']).max():5.0f} {abs(r['torque_cmd_y_Nm']).max():5.0f} real {abs(r['torque_x_Nm']).max():5.0f} {abs(r['torque_y_Nm']).max():5.0f} fly {abs(r['flywheel_angle_x_rad']).max():.2f} {abs(r['flywheel_angle_y_rad']).max():.2f} grf {r['grf_z_N'].min():5.0f} cperr {r['cp_error_m'].max():.3f} clr {cl:.0f} fb {r['wbc_fallback'].sum():.0f}")
