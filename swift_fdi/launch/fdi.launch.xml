<?xml version="1.0"?>
<!-- The health monitor against any IMU source: the moving-mean filter, the elevator and
     aileron SVM detectors, the fault isolator, the control-response monitor and the
     effectiveness estimator (these two also need /swift/actuators/demand; without it, they
     say WARN). Subscribes to /swift/imu (sensor_msgs/Imu,
     FLU base_link or FRD base_link_frd), publishes /swift/imu/filtered and /diagnostics.
     Every parameter, at its default, is in config/fdi.yaml (docs/design.md "Parameters"); copy
     it and pass params_file:=my.yaml, or change the changeable ones at run time. -->
<launch>
  <arg name="namespace" default="" description="namespace of the monitor nodes and their topics, /clock included (the vehicle's sim time); their statuses carry it, hardware_id names it as the vehicle"/>
  <arg name="model_dir" default="" description="folder with the models and manifest.json; empty = the models shipped with swift_fdi"/>
  <arg name="svm_features" default="imu" description="what the SVM detectors and the isolator classify: imu (the filtered IMU, the paper's models) or innovation (the effectiveness estimator's normalised innovations: the residual models; needs estimator:=true)"/>
  <arg name="use_sim_time" default="true" description="follow /clock (the simulator, or a bag played with its clock)"/>
  <arg name="params_file" default="$(find-pkg-share swift_fdi)/config/fdi.yaml" description="ROS 2 parameter file for the monitor nodes"/>
  <arg name="estimator" default="true" description="run the effectiveness_estimator (the model-based monitor: needs /swift/imu and /swift/actuators/demand)"/>
  <arg name="turbulence" default="light" description="turbulence level the flight expects (the effectiveness estimator's model, the SVM detectors' alarm rule, the control-response thresholds): none, light, moderate"/>
  <arg name="composed" default="false" description="true: the monitors as nodes of one process (monitor_container, same names, topics and statuses); false: a process each"/>
  <arg name="aggregate" default="true" description="run the diagnostic_aggregator (/diagnostics_agg, the tree rqt_robot_monitor reads)"/>

  <!-- composed:=false: each monitor its own process -->
  <group unless="$(var composed)">
    <node pkg="swift_fdi" exec="imu_filter" name="imu_filter" namespace="$(var namespace)" output="screen">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="svm_detector" name="elevator_detector" namespace="$(var namespace)" output="screen">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="surface" value="elevator"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="features" value="$(var svm_features)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="svm_detector" name="aileron_detector" namespace="$(var namespace)" output="screen">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="surface" value="aileron"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="features" value="$(var svm_features)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="control_response" name="control_response" namespace="$(var namespace)" output="screen">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="effectiveness_estimator" name="effectiveness_estimator" namespace="$(var namespace)" output="screen" if="$(var estimator)">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="fault_isolator" name="fault_isolator" namespace="$(var namespace)" output="screen">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="features" value="$(var svm_features)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
  </group>
  <!-- composed:=true: the same nodes in one process (monitor_container), samples handed on in-process -->
  <group if="$(var composed)">
    <node pkg="swift_fdi" exec="monitor_container" name="monitor_container" namespace="$(var namespace)" output="screen" if="$(var estimator)">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="features" value="$(var svm_features)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
    </node>
    <node pkg="swift_fdi" exec="monitor_container" name="monitor_container" namespace="$(var namespace)" output="screen" unless="$(var estimator)">
      <remap from="/clock" to="clock"/>
      <param from="$(var params_file)"/>
      <param name="model_dir" value="$(var model_dir)"/>
      <param name="features" value="$(var svm_features)"/>
      <param name="turbulence" value="$(var turbulence)"/>
      <param name="use_sim_time" value="$(var use_sim_time)"/>
      <param name="monitors" value="[imu_filter, elevator_detector, aileron_detector, control_response, fault_isolator]"/>
    </node>
  </group>
  <node pkg="swift_fdi" exec="diagnostic_aggregator" name="diagnostic_aggregator" namespace="$(var namespace)" output="screen" if="$(var aggregate)">
    <remap from="/clock" to="clock"/>
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
</launch>
