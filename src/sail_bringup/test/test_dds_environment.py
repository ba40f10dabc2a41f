"""The graph's nodes run with the Fast DDS profile of sail_bringup (history memory
allocated per sample and freed with it). Over a 10^5-period soak under hostile traffic
(``python -m sail_bringup.soak --periods 100000``) rmw_fastrtps's own policy,
PREALLOCATED_WITH_REALLOC, left the power monitor 28 MB larger after its warm-up and the
controller 8.8 MB (each history slot kept as large as the largest refused sample it had
held); with the profile, +3.3 MB and +0.1 MB, flat after 2e4 periods
(docs/threat-model.md, "Memory")."""

import xml.etree.ElementTree as ET

import pytest

from sail_bringup import launch, paths

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def test_the_nodes_get_the_installed_profile_and_keep_rmws_publication_mode():
    env = launch.dds_environment({"ROS_DOMAIN_ID": "7"})
    profile = env["FASTRTPS_DEFAULT_PROFILES_FILE"]
    assert profile == str(paths.config_file(launch.FAST_DDS_PROFILE))
    assert env["RMW_FASTRTPS_USE_QOS_FROM_XML"] == "1" and env["ROS_DOMAIN_ID"] == "7"
    root = ET.parse(profile).getroot()
    for kind in ("data_writer", "data_reader"):
        (entity,) = root.findall(f"{NS}{kind}")
        assert entity.get("is_default_profile") == "true"
        assert entity.find(f"{NS}historyMemoryPolicy").text == "DYNAMIC"
    # With RMW_FASTRTPS_USE_QOS_FROM_XML the publication mode is the XML's: rmw_fastrtps's
    # own default is kept, synchronous in the wheels' 8.4.3 (its library says "Using
    # default SYNCHRONOUS publishing mode"). This file said asynchronous, believing it the
    # default: a writer's background thread then sends each sample, and the graph's turn
    # ran slower (test_profile's turn beside two CPU burners, 4 runs each: real-time
    # factor 150-209 against 245-263 synchronous); a KEEP_LAST history can also overwrite
    # what that thread has not sent yet (a fresh-clone CI's recording held 0.898 states a
    # period, test_profile.py; not seen again in those 8 runs).
    mode = root.find(f"{NS}data_writer/{NS}qos/{NS}publishMode/{NS}kind")
    assert mode.text == "SYNCHRONOUS"


@pytest.mark.parametrize("theirs", [
    {"FASTRTPS_DEFAULT_PROFILES_FILE": "/their/profile.xml"},
    {"FASTDDS_DEFAULT_PROFILES_FILE": "/their/profile.xml"},
    {"RMW_FASTRTPS_USE_QOS_FROM_XML": "0"},
    {"RMW_FASTRTPS_PUBLICATION_MODE": "ASYNCHRONOUS"},
    {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
])
def test_a_users_own_dds_configuration_is_left_as_it_is(theirs):
    assert launch.dds_environment(dict(theirs)) == theirs


def test_a_graph_passes_the_profile_to_its_nodes():
    graph = launch.Graph([], env={"PATH": "/usr/bin"})
    assert graph.env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith(launch.FAST_DDS_PROFILE)
