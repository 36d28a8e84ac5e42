<?xml version="1.0"?>
<!-- Software in the loop: the SWIFT simulator (the time source), the LQR controller and the
     health monitor (fdi.launch.xml). Inject a fault through /swift/inject_fault, e.g. with
     the swift-fdi inject command (README). -->
<launch>
  <arg name="namespace" default="" description="namespace of every node and topic, /clock included (each aircraft keeps its own sim time; /diagnostics stays global)"/>
  <arg name="real_time_factor" default="1.0" description="sim seconds per wall second (1 = real time)"/>
  <arg name="imu_rate_hz" default="50.0" description="IMU rate; the shipped models are trained at 50 Hz"/>
  <arg name="physics_rate_hz" default="200.0" description="integration rate of the 6-DOF model"/>
  <arg name="control_rate_hz" default="50.0" description="rate of the LQR controller's commands"/>
  <arg name="design" default="lqr" description="controller: lqr (elevator + lateral loops), elevator, lateral"/>
  <arg name="speed_feedback" default="inertial" description="the forward speed the controller feeds back: inertial (odometry, the paper's) or airspeed (the pitot, /swift/pitot: holds airspeed in gusts)"/>
  <arg name="turbulence" default="none" description="Dryden turbulence: none, light, moderate"/>
  <arg name="excitation" default="default" description="pilot inputs: default (elevator 3-2-1-1s, aileron doublets), elevator (3-2-1-1s only, for design:=elevator), none, or active (default and a 1 degree multisine on elevator and aileron)"/>
  <arg name="seed" default="0" description="seed of turbulence and IMU noise"/>
  <arg name="duration_s" default="3600.0" description="the flight ends after this many sim seconds"/>
  <arg name="model_dir" default="" description="models for the monitors; empty = shipped models"/>
  <arg name="svm_features" default="imu" description="what the SVM monitors classify: imu (the paper's models) or innovation (the residual models, on the effectiveness estimator's innovations)"/>
  <arg name="open_loop" default="false" description="no controller: the surfaces hold trim plus the excitation (use excitation:=elevator; the spiral mode is unstable)"/>
  <arg name="fdi" default="true" description="start the health monitor too"/>
  <arg name="controller_in_simulator" default="false" description="true: the simulator and the LQR controller in one process (sil_container; for pure simulation runs, the lockstep loop without DDS); false: a process each"/>
  <arg name="composed" default="false" description="the monitors as one process (monitor_container) instead of a process each"/>
  <arg name="aggregate" default="true" description="with the monitor, its diagnostic_aggregator (/diagnostics_agg)"/>
  <arg name="wait_for_imu_subscribers" default="0" description="the flight starts when this many nodes subscribe to /swift/imu (e.g. a recorder)"/>
  <arg name="keep_running" default="false" description="false: the launch ends when the flight does (duration_s); true: the nodes run on"/>

  <!-- the simulator and the controller, a process each (the default) -->
  <group unless="$(var controller_in_simulator)">
    <node pkg="swift_sim" exec="simulator" name="simulator" namespace="$(var namespace)" output="screen" on_exit="shutdown">
      <remap from="/clock" to="clock"/>
      <param name="real_time_factor" value="$(var real_time_factor)"/>
      <param name="imu_rate_hz" value="$(var imu_rate_hz)"/>
      <param name="physics_rate_hz" value="$(var physics_rate_hz)"/>
      <param name="control_rate_hz" value="$(var control_rate_hz)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="excitation" value="$(var excitation)"/>
      <param name="seed" value="$(var seed)"/>
      <param name="duration_s" value="$(var duration_s)"/>
      <param name="wait_for_imu_subscribers" value="$(var wait_for_imu_subscribers)"/>
      <param name="open_loop" value="$(var open_loop)"/>
      <param name="keep_running" value="$(var keep_running)"/>
    </node>
    <node pkg="swift_control" exec="lqr_controller" name="lqr_controller" namespace="$(var namespace)" output="screen" unless="$(var open_loop)">
      <remap from="/clock" to="clock"/>
      <param name="design" value="$(var design)"/>
      <param name="speed_feedback" value="$(var speed_feedback)"/>
      <param name="control_rate_hz" value="$(var control_rate_hz)"/>
      <param name="use_sim_time" value="true"/>
    </node>
  </group>
  <!-- controller_in_simulator:=true: both in one process (sil_container), for pure simulation runs -->
  <group if="$(var controller_in_simulator)">
    <node pkg="swift_control" exec="sil_container" name="sil_container" namespace="$(var namespace)" output="screen" on_exit="shutdown">
      <remap from="/clock" to="clock"/>
      <param name="real_time_factor" value="$(var real_time_factor)"/>
      <param name="imu_rate_hz" value="$(var imu_rate_hz)"/>
      <param name="physics_rate_hz" value="$(var physics_rate_hz)"/>
      <param name="control_rate_hz" value="$(var control_rate_hz)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="excitation" value="$(var excitation)"/>
      <param name="seed" value="$(var seed)"/>
      <param name="duration_s" value="$(var duration_s)"/>
      <param name="wait_for_imu_subscribers" value="$(var wait_for_imu_subscribers)"/>
      <param name="open_loop" value="$(var open_loop)"/>
      <param name="keep_running" value="$(var keep_running)"/>
      <param name="design" value="$(var design)"/>
      <param name="speed_feedback" value="$(var speed_feedback)"/>
    </node>
  </group>
  <include file="$(find-pkg-share swift_fdi)/launch/fdi.launch.xml" if="$(var fdi)">
    <arg name="namespace" value="$(var namespace)"/>
    <arg name="model_dir" value="$(var model_dir)"/>
    <arg name="svm_features" value="$(var svm_features)"/>
    <arg name="aggregate" value="$(var aggregate)"/>
    <arg name="composed" value="$(var composed)"/>
    <arg name="turbulence" value="$(var turbulence)"/>
  </include>
</launch>
