<mujoco model="MIMo">

	<!-- We use the first three user values on actuators to store the muscle model parameters. The first is VMAX, the next two are FMAX.-->
	<size nuser_actuator="3"/>

	<default>
		<default class="mimo">
        	<joint limited="true" damping=".1" stiffness=".1" armature="0.001" solimplimit="0.98 0.99 0.001 .5 1" solreflimit="0.02 1"/>
        	<geom condim="3" material="skin" friction="1 0.005 0.0002" solimp="0.95 0.99 0.001 0.5 1" solref="0.005 1"/>
        	<motor ctrlrange="-1 1" ctrllimited="true" forcelimited="true"/>
		</default>
    </default>

    <asset>

		<material name="skin" rgba="0.95 0.8 0.5 1" specular=".15" shininess=".7"/>
		<material name="buttons" rgba=".05 .05 .05 1" specular=".9" shininess=".9"/>
		<material name="head" specular=".0" shininess=".0"/>
		<material name="top_up" rgba=".1 .5 0.0 1" specular=".0" shininess=".0"/>
		<material name="top_middle" rgba=".1 .5 0.0 1" specular=".0" shininess=".0"/>
		<material name="top_down" rgba=".1 .5 0.0 1" specular=".0" shininess=".0"/>
		<material name="top_sleeve" specular=".0" shininess=".0"/>
		<material name="pants_up" rgba="0.1 0.1 0.6 1" specular=".0" shininess=".0"/>
		<material name="pants_down" rgba="0.1 0.1 0.6 1" specular=".0" shininess=".0"/>
		<material name="pants_leg" specular=".0" shininess=".0"/>
		<material name="eye_left" specular=".0" shininess=".0"/>
		<material name="eye_right" specular=".0" shininess=".0"/>

    </asset>
	
	<!-- Internal contacts should not have friction to reduce "getting stuck" on ourselves-->
	<contact>
		<pair geom1="lb" geom2="ub1" condim="1"/>
		<exclude body1="left_eye" body2="upper_body"/>
		<exclude body1="right_eye" body2="upper_body"/>
	</contact>
	
	<tendon>
		<fixed class="mimo" name="hip_bend" limited="true" range="-.01 .01">
			<joint joint="robot:hip_bend1" coef="1"/>
			<joint joint="robot:hip_bend2" coef="-1"/>
		</fixed>
		<fixed class="mimo" name="hip_rotation" limited="true" range="-.01 .01">
			<joint joint="robot:hip_rot1" coef="1"/>
			<joint joint="robot:hip_rot2" coef="-1"/>
		</fixed>
		<fixed class="mimo" name="hip_lean" limited="true" range="-.01 .01">
			<joint joint="robot:hip_lean1" coef="1"/>
			<joint joint="robot:hip_lean2" coef="-.5"/>
		</fixed>
		<fixed class="mimo" name="head_limits1" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_swivel" coef="1"/>
			<joint joint="robot:head_tilt_side" coef="1"/>
		</fixed>
		<fixed class="mimo" name="head_limits2" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_tilt" coef="1"/>
			<joint joint="robot:head_tilt_side" coef="1"/>
		</fixed>
		<fixed class="mimo" name="head_limits3" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_swivel" coef="1"/>
			<joint joint="robot:head_tilt" coef="1"/>
		</fixed>
		<fixed class="mimo" name="head_limits1_sym" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_swivel" coef="1"/>
			<joint joint="robot:head_tilt_side" coef="-1"/>
		</fixed>
		<fixed class="mimo" name="head_limits2_sym" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_tilt" coef="1"/>
			<joint joint="robot:head_tilt_side" coef="-1"/>
		</fixed>
		<fixed class="mimo" name="head_limits3_sym" limited="true" range="-2.1 2.1">
			<joint joint="robot:head_swivel" coef="1"/>
			<joint joint="robot:head_tilt" coef="-1"/>
		</fixed>
	</tendon>
	
	<sensor>
		<accelerometer name="vestibular_acc" site="vestibular"/>
		<gyro name="vestibular_gyro" site="vestibular"/>
		
		<torque name="proprio:neck" site="torque_neck"/>
		<torque name="proprio:left_eye" site="torque_left_eye"/>
		<torque name="proprio:right_eye" site="torque_right_eye"/>
		
		<torque name="proprio:trunk_upper" site="torque_ub"/>
		<torque name="proprio:trunk_lower" site="torque_lb"/>
		
		<torque name="proprio:right_shoulder" site="torque_right_shoulder"/>
		<torque name="proprio:right_elbow" site="torque_right_elbow"/>
		<torque name="proprio:right_wrist" site="torque_right_wrist"/>
		<torque name="proprio:right_fingers" site="torque_right_fingers"/>
		
		<torque name="proprio:left_shoulder" site="torque_left_shoulder"/>
		<torque name="proprio:left_elbow" site="torque_left_elbow"/>
		<torque name="proprio:left_wrist" site="torque_left_wrist"/>
		<torque name="proprio:left_fingers" site="torque_left_fingers"/>
		
		<torque name="proprio:right_hip" site="torque_right_hip"/>
		<torque name="proprio:right_knee" site="torque_right_knee"/>
		<torque name="proprio:right_ankle" site="torque_right_ankle"/>
		<torque name="proprio:right_toes" site="torque_right_toes"/>
		
		<torque name="proprio:left_hip" site="torque_left_hip"/>
		<torque name="proprio:left_knee" site="torque_left_knee"/>
		<torque name="proprio:left_ankle" site="torque_left_ankle"/>
		<torque name="proprio:left_toes" site="torque_left_toes"/>
	</sensor>

    <actuator>
		<motor class="mimo"	name="act:hip_bend" 						joint="robot:hip_bend1" 				gear="10.58" 		forcerange="-1 .765"	user=".8574 32.93 22.97"/>
		<motor class="mimo"	name="act:hip_twist" 						joint="robot:hip_rot1" 					gear="3.63" 		forcerange="-1 1"		user="1.699 8.136 8.136"/>
		<motor class="mimo"	name="act:hip_lean" 						joint="robot:hip_lean1" 				gear="7.25" 		forcerange="-1 1"		user="1.278 1.264 1.264"/>

		<motor class="mimo"	name="act:head_swivel" 						joint="robot:head_swivel" 				gear="1.8" 			forcerange="-1 1"		user=".6665 24.87 24.87"/>
		<motor class="mimo"	name="act:head_tilt" 						joint="robot:head_tilt" 				gear="3.3" 			forcerange="-1 .55"		user=".9338 31.39 16.86"/>
		<motor class="mimo"	name="act:head_tilt_side" 					joint="robot:head_tilt_side" 			gear="1.8" 			forcerange="-1 1"		user="1.068 15.69 15.69"/>

		<motor class="mimo" name="act:left_eye_horizontal" 				joint="robot:left_eye_horizontal" 		gear=".0054" 		forcerange="-1 1"		user="5.110 .03025 .03025"/>
		<motor class="mimo" name="act:left_eye_vertical" 				joint="robot:left_eye_vertical" 		gear=".0054" 		forcerange="-1 1"		user="6.179 .02619 .02771"/>
		<motor class="mimo" name="act:left_eye_torsional" 				joint="robot:left_eye_torsional" 		gear=".0037" 		forcerange="-1 1"		user="25.03 .003686 .003686"/>
		<motor class="mimo" name="act:right_eye_horizontal" 			joint="robot:right_eye_horizontal" 		gear=".0054" 		forcerange="-1 1"		user="5.110 .03025 .03025"/>
		<motor class="mimo" name="act:right_eye_vertical" 				joint="robot:right_eye_vertical" 		gear=".0054" 		forcerange="-1 1"		user="6.179 .02619 .02771"/>
		<motor class="mimo" name="act:right_eye_torsional" 				joint="robot:right_eye_torsional" 		gear=".0037" 		forcerange="-1 1"		user="25.03 .003686 .003686"/>

		<motor class="mimo"	name="act:right_shoulder_horizontal" 		joint="robot:right_shoulder_horizontal" gear="1.8" 			forcerange="-1 1"		user="1.811 18.80 15.30"/>
		<motor class="mimo"	name="act:right_shoulder_abduction" 		joint="robot:right_shoulder_ad_ab" 		gear="4" 			forcerange="-.6875 1"	user=".8793 44.17 69.23"/>
		<motor class="mimo"	name="act:right_shoulder_internal" 			joint="robot:right_shoulder_rotation" 	gear="2.5" 			forcerange="-1 .64"		user="1.498 25.09 17.10"/>
		<motor class="mimo"	name="act:right_elbow" 						joint="robot:right_elbow" 				gear="3.6" 			forcerange="-1 .83"		user="1.566 35.43 27.04"/>
		<motor class="mimo"	name="act:right_wrist_rotation" 			joint="robot:right_hand1" 				gear=".7"			forcerange="-1 1"		user="1.513 7.842 7.842"/>
		<motor class="mimo"	name="act:right_wrist_flexion" 				joint="robot:right_hand2" 				gear="1.24"			forcerange="-1 .57"		user="1.455 13.66 7.874"/>
		<motor class="mimo"	name="act:right_wrist_ulnar" 				joint="robot:right_hand3" 				gear=".95"			forcerange="-.87 1"		user="2.254 5.155 6.021"/>
		<motor class="mimo" name="act:right_fingers" 					joint="robot:right_fingers" 			gear=".69"			forcerange="-1 .33" 	user="3.019 6.854 2.551"/>
		
		<motor class="mimo"	name="act:left_shoulder_horizontal" 		joint="robot:left_shoulder_horizontal" 	gear="1.8" 			forcerange="-1 1"		user="1.811 18.80 15.30"/>
		<motor class="mimo"	name="act:left_shoulder_abduction" 			joint="robot:left_shoulder_ad_ab" 		gear="4" 			forcerange="-.6875 1"	user=".8793 44.17 69.23"/>
		<motor class="mimo"	name="act:left_shoulder_internal" 			joint="robot:left_shoulder_rotation" 	gear="2.5" 			forcerange="-1 .64"		user="1.498 25.09 17.10"/>
		<motor class="mimo"	name="act:left_elbow" 						joint="robot:left_elbow" 				gear="3.6" 			forcerange="-1 .83"		user="1.566 35.43 27.04"/>
		<motor class="mimo"	name="act:left_wrist_rotation" 				joint="robot:left_hand1"  				gear=".7"			forcerange="-1 1"		user="1.513 7.842 7.842"/>
		<motor class="mimo"	name="act:left_wrist_flexion" 				joint="robot:left_hand2"  				gear="1.24"			forcerange="-1 .57"		user="1.455 13.66 7.874"/>
		<motor class="mimo"	name="act:left_wrist_ulnar" 				joint="robot:left_hand3"  				gear=".95"			forcerange="-.87 1"		user="2.254 5.155 6.021"/>
		<motor class="mimo" name="act:left_fingers" 					joint="robot:left_fingers" 				gear=".69" 			forcerange="-1 .33" 	user="3.019 6.854 2.551"/>
		
		<motor class="mimo"	name="act:right_hip_flex" 					joint="robot:right_hip1" 				gear="8" 			forcerange="-1 1"		user="1.083 71.25 92.49"/>
		<motor class="mimo"	name="act:right_hip_abduction" 				joint="robot:right_hip2" 				gear="6.24" 		forcerange="-1 1"		user="1.488 24.81 29.20"/>
		<motor class="mimo"	name="act:right_hip_rotation" 				joint="robot:right_hip3" 				gear="3.54" 		forcerange="-.75 1"		user="1.860 12.32 15.78"/>
		<motor class="mimo"	name="act:right_knee" 						joint="robot:right_knee" 				gear="10" 			forcerange="-.65 1"		user="1.450 63.16 89.27"/>
		<motor class="mimo"	name="act:right_foot_flexion" 				joint="robot:right_foot1" 				gear="3.78"			forcerange="-1 .5"		user="1.430 21.34 11.87"/>
		<motor class="mimo"	name="act:right_foot_inversion" 			joint="robot:right_foot2" 				gear="1.16"			forcerange="-.91 1"		user="1.988 4.184 4.645"/>
		<motor class="mimo"	name="act:right_foot_rotation" 				joint="robot:right_foot3"	 			gear="1.2"			forcerange="-1 1"		user="2.688 3.868 3.625"/>
		<motor class="mimo"	name="act:right_toes" 						joint="robot:right_toes"	 			gear=".33"			forcerange="-1 .3" 		user="1.290 2.947 .8440"/>

		<motor class="mimo"	name="act:left_hip_flex" 					joint="robot:left_hip1" 				gear="8" 			forcerange="-1 1"		user="1.083 71.25 92.49"/>
		<motor class="mimo"	name="act:left_hip_abduction" 				joint="robot:left_hip2" 				gear="6.24" 		forcerange="-1 1"		user="1.488 24.81 29.20"/>
		<motor class="mimo"	name="act:left_hip_rotation" 				joint="robot:left_hip3"					gear="3.54" 		forcerange="-.75 1"		user="1.860 12.32 15.78"/>
		<motor class="mimo"	name="act:left_knee" 						joint="robot:left_knee" 				gear="10" 			forcerange="-.65 1"		user="1.450 63.16 89.27"/>
		<motor class="mimo"	name="act:left_foot_flexion" 				joint="robot:left_foot1" 				gear="3.78"			forcerange="-1 .5"		user="1.430 21.34 11.87"/>
		<motor class="mimo"	name="act:left_foot_inversion" 				joint="robot:left_foot2" 				gear="1.16"			forcerange="-.91 1"		user="1.988 4.184 4.645"/>
		<motor class="mimo"	name="act:left_foot_rotation" 				joint="robot:left_foot3" 				gear="1.2"			forcerange="-1 1"		user="2.688 3.868 3.625"/>
		<motor class="mimo"	name="act:left_toes" 						joint="robot:left_toes"	 				gear=".33"			forcerange="-1 .3" 		user="1.290 2.947 .8440"/>
	</actuator>

	<equality> <!-- These contraints are used for joint locking during runtime -->
		<joint name="robot:hip_lean1" 					joint1="robot:hip_lean1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:hip_rot1" 					joint1="robot:hip_rot1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:hip_bend1" 					joint1="robot:hip_bend1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:hip_lean2" 					joint1="robot:hip_lean2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:hip_rot2" 					joint1="robot:hip_rot2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:hip_bend2" 					joint1="robot:hip_bend2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:head_swivel" 				joint1="robot:head_swivel" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:head_tilt" 					joint1="robot:head_tilt" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:head_tilt_side" 				joint1="robot:head_tilt_side" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_eye_horizontal" 		joint1="robot:left_eye_horizontal" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_eye_vertical" 			joint1="robot:left_eye_vertical" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_eye_torsional" 			joint1="robot:left_eye_torsional" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_eye_horizontal" 		joint1="robot:right_eye_horizontal" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_eye_vertical" 			joint1="robot:right_eye_vertical" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_eye_torsional" 		joint1="robot:right_eye_torsional" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_shoulder_horizontal" 	joint1="robot:right_shoulder_horizontal" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_shoulder_ad_ab" 		joint1="robot:right_shoulder_ad_ab" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_shoulder_rotation" 	joint1="robot:right_shoulder_rotation" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_elbow" 				joint1="robot:right_elbow" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hand1" 				joint1="robot:right_hand1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hand2" 				joint1="robot:right_hand2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hand3" 				joint1="robot:right_hand3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_fingers" 				joint1="robot:right_fingers" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_shoulder_horizontal" 	joint1="robot:left_shoulder_horizontal" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_shoulder_ad_ab" 		joint1="robot:left_shoulder_ad_ab" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_shoulder_rotation" 		joint1="robot:left_shoulder_rotation" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_elbow" 					joint1="robot:left_elbow" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hand1" 					joint1="robot:left_hand1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hand2" 					joint1="robot:left_hand2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hand3" 					joint1="robot:left_hand3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_fingers" 				joint1="robot:left_fingers" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hip1" 					joint1="robot:right_hip1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hip2" 					joint1="robot:right_hip2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_hip3" 					joint1="robot:right_hip3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_knee" 					joint1="robot:right_knee" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_foot1" 				joint1="robot:right_foot1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_foot2" 				joint1="robot:right_foot2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_foot3" 				joint1="robot:right_foot3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:right_toes" 					joint1="robot:right_toes" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hip1" 					joint1="robot:left_hip1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hip2" 					joint1="robot:left_hip2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_hip3" 					joint1="robot:left_hip3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_knee" 					joint1="robot:left_knee" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_foot1" 					joint1="robot:left_foot1" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_foot2" 					joint1="robot:left_foot2" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_foot3" 					joint1="robot:left_foot3" active="false" polycoef="0 1 0 0 0"/>
		<joint name="robot:left_toes" 					joint1="robot:left_toes" active="false" polycoef="0 1 0 0 0"/>
	</equality>
	
</mujoco>
