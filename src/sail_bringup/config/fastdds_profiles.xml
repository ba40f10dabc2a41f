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
     RMW_FASTRTPS_PUBLICATION_MODE, which the XML would override, leaves this file out. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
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
