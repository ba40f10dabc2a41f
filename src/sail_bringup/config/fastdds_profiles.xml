<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of the graph's nodes (sail_bringup.launch.dds_environment sets
     FASTRTPS_DEFAULT_PROFILES_FILE to it, with RMW_FASTRTPS_USE_QOS_FROM_XML=1, unless a
     profile file is already set). Every other QoS comes from the nodes' code.

     historyMemoryPolicy DYNAMIC: a sample's buffer is allocated when it comes and freed
     when it goes. rmw_fastrtps's own choice, PREALLOCATED_WITH_REALLOC, keeps each
     history slot as large as the largest sample it ever held: a neighbour's 256 kB
     strings (refused by every validator) left the power monitor 28 MB larger after
     10^5 periods, the controller 8.8 MB (docs/threat-model.md, "Memory").
     publishMode SYNCHRONOUS: what rmw_fastrtps (8.4.3, the wheels') uses without the XML
     ("Using default SYNCHRONOUS publishing mode", librmw_fastrtps_shared_cpp). A user's
     RMW_FASTRTPS_PUBLICATION_MODE, which the XML would override, leaves this file out.

     leaseDuration 3 s, leaseAnnouncement 1 s (Fast DDS's defaults: 20 s and 3 s): a node
     killed (SIGKILL, a crash) sends no goodbye, and its endpoints stay in every other
     participant's graph until its lease runs out. Meanwhile a goal request written to
     its action server reaches the dead one alone (the restarted controller's reader
     matches after the write, and a request is volatile) and is never answered: after a
     kill -9, 5 of 5 goals sent at once to the restarted controller were lost, and three
     fresh-clone CIs timed out waiting for goals to be accepted after a test that killed
     a controller on the same domain. With 3 s the dead node is gone from the graph 3 s
     after the kill (measured: the publishers of /reorient/_action/status listed each
     0.5 s after a kill -9: the dead one left at 3.0 s, at 20 s before). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="sail_default_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>3</sec></leaseDuration>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="sail_default_writer" is_default_profile="true">
    <qos>
      <publishMode>
        <kind>SYNCHRONOUS</kind>
      </publishMode>
    </qos>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="sail_default_reader" is_default_profile="true">
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_reader>
</profiles>
