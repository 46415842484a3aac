<mujoco model="placeholder"/>
