<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 permissions policy for one vehicle of the sail graph (docs/threat-model.md).
     One enclave per node; each may publish only the topics it owns. For a vehicle in a
     namespace, prefix ns="/" and the enclave paths with it. -->
<policy version="0.2.0"
        xmlns:xi="http://www.w3.org/2001/XInclude">
  <enclaves>
    <enclave path="/sail/plant">
      <profiles>
        <profile ns="/" node="plant">
          <topics publish="ALLOW">
            <topic>clock</topic>
            <topic>sail_state</topic>
            <topic>sail_description</topic>
            <topic>reflectivity_applied</topic>
            <topic>imu</topic>
            <topic>film_shape</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>reflectivity_cmd</topic>
            <topic>parameter_events</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/sail/controller">
      <profiles>
        <profile ns="/" node="controller">
          <topics publish="ALLOW">
            <topic>reflectivity_cmd</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>clock</topic>
            <topic>sail_state</topic>
            <topic>sail_description</topic>
            <topic>energy</topic>
            <topic>attitude_estimate</topic>
            <topic>parameter_events</topic>
          </topics>
          <actions execute="ALLOW">
            <action>reorient</action>
          </actions>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/sail/power_monitor">
      <profiles>
        <profile ns="/" node="power_monitor">
          <topics publish="ALLOW">
            <topic>energy</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>clock</topic>
            <topic>reflectivity_applied</topic>
            <topic>sail_description</topic>
            <topic>reorient/_action/status</topic>
            <topic>parameter_events</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/sail/recorder">
      <profiles>
        <profile ns="/" node="recorder">
          <topics publish="ALLOW">
            <topic>rosout</topic>
            <topic>diagnostics</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>*</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
