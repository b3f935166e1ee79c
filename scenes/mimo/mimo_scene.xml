<!-- MIMo, the 18-month infant model of trieschlab/MIMo (MIT, see LICENSE and SOURCE.md), in a
     scene of hertz-head-drop's own: a plane floor named "floor" standing for the surface
     "aluminium" of scenes/registry (the paper's rigid plate: the law graded against is the age
     group's k on it; the floor's own contact is MIMo's showroom default, solref 0.005 1,
     solimp 0.95 0.99 0.001 0.5 1, condim 3), MIMo on a free joint, standing
     in its reference pose. timestep 1e-4 s resolves a head impact (MIMo's scenes use 5 ms,
     which cannot: a 9 ms pulse would be two steps). Keyframes name the poses of the falls the
     suite studies. -->
<mujoco model="MIMo drop scene">
    <compiler inertiafromgeom="true" angle="degree"/>
    <option timestep="0.0001" iterations="50" tolerance="1e-10" solver="Newton" jacobian="dense" cone="elliptic"
            impratio="1.0"/>
    <size nconmax="1000" njmax="5000"/>
    <default>
        <geom material="skin" condim="3" solimp="0.95 0.99 0.001 0.5 1" solref="0.005 1"/>
    </default>
    <include file="MIMo_meta.xml"/>
    <worldbody>
        <geom name="floor" pos="0 0 0" size="0 0 .25" type="plane" condim="3" rgba="0.3 0.35 0.4 1"/>
        <body name="mimo_location" pos="0 0 .5" euler="0 0 0">
            <freejoint name="mimo_root"/>
            <include file="MIMo_model.xml"/>
        </body>
    </worldbody>
    <!-- poses of the falls the suite studies (generated: hips flexed 90 deg for sitting; the lowest
         point on the floor); MIMo's joint springs act from the reference pose, so the legs move as it falls -->
    <keyframe>
        <key name="standing" qpos="0 0 0.329 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
        <key name="sitting" qpos="0 0 0.0479 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 -1.5708 0 0 0 0 0 0 0 -1.5708 0 0 0 0 0 0 0"/>
    </keyframe>
</mujoco>
