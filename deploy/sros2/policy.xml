<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 permissions of the pneumatic teleoperation graph (python -m pneu_msgs_py.sros2): each enclave may
     publish, subscribe and serve only its own topics and services. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/pneu/master">
      <profiles>
        <profile ns="/" node="pneu_master">
          <topics publish="ALLOW">
            <topic>diagnostics</topic>
            <topic>master/pressure_n</topic>
            <topic>master/pressure_p</topic>
            <topic>master/state</topic>
            <topic>master/status</topic>
            <topic>master/valve_cmd</topic>
            <topic>parameter_events</topic>
            <topic>rosout</topic>
            <topic>~/transition_event</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>master/slave_state</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/pneu/slave">
      <profiles>
        <profile ns="/" node="pneu_slave">
          <topics publish="ALLOW">
            <topic>diagnostics</topic>
            <topic>parameter_events</topic>
            <topic>rosout</topic>
            <topic>slave/contact</topic>
            <topic>slave/pressure_n</topic>
            <topic>slave/pressure_p</topic>
            <topic>slave/state</topic>
            <topic>slave/status</topic>
            <topic>slave/valve_cmd</topic>
            <topic>~/transition_event</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>slave/enable</topic>
            <topic>slave/master_state</topic>
          </topics>
          <services reply="ALLOW">
            <service>slave/enable</service>
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/pneu/channel">
      <profiles>
        <profile ns="/" node="pneu_channel">
          <topics publish="ALLOW">
            <topic>channel/status</topic>
            <topic>diagnostics</topic>
            <topic>master/slave_state</topic>
            <topic>parameter_events</topic>
            <topic>rosout</topic>
            <topic>slave/master_state</topic>
            <topic>~/transition_event</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>master/state</topic>
            <topic>slave/state</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/pneu/recorder">
      <profiles>
        <profile ns="/" node="pneu_recorder">
          <topics publish="ALLOW">
            <topic>diagnostics</topic>
            <topic>parameter_events</topic>
            <topic>recorder/status</topic>
            <topic>rosout</topic>
            <topic>scenario</topic>
            <topic>~/transition_event</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>channel/status</topic>
            <topic>master/pressure_n</topic>
            <topic>master/pressure_p</topic>
            <topic>master/slave_state</topic>
            <topic>master/state</topic>
            <topic>master/status</topic>
            <topic>master/valve_cmd</topic>
            <topic>recorder/status</topic>
            <topic>scenario</topic>
            <topic>slave/contact</topic>
            <topic>slave/enable</topic>
            <topic>slave/master_state</topic>
            <topic>slave/pressure_n</topic>
            <topic>slave/pressure_p</topic>
            <topic>slave/state</topic>
            <topic>slave/status</topic>
            <topic>slave/valve_cmd</topic>
          </topics>
          <services reply="ALLOW">
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/pneu/coordinator">
      <profiles>
        <profile ns="/" node="pneu_coordinator">
          <topics publish="ALLOW">
            <topic>parameter_events</topic>
            <topic>rosout</topic>
          </topics>
          <services request="ALLOW">
            <service>pneu_channel/change_state</service>
            <service>pneu_channel/describe_parameters</service>
            <service>pneu_channel/get_available_states</service>
            <service>pneu_channel/get_available_transitions</service>
            <service>pneu_channel/get_parameter_types</service>
            <service>pneu_channel/get_parameters</service>
            <service>pneu_channel/get_state</service>
            <service>pneu_channel/get_transition_graph</service>
            <service>pneu_channel/get_type_description</service>
            <service>pneu_channel/list_parameters</service>
            <service>pneu_channel/set_parameters</service>
            <service>pneu_channel/set_parameters_atomically</service>
            <service>pneu_master/change_state</service>
            <service>pneu_master/describe_parameters</service>
            <service>pneu_master/get_available_states</service>
            <service>pneu_master/get_available_transitions</service>
            <service>pneu_master/get_parameter_types</service>
            <service>pneu_master/get_parameters</service>
            <service>pneu_master/get_state</service>
            <service>pneu_master/get_transition_graph</service>
            <service>pneu_master/get_type_description</service>
            <service>pneu_master/list_parameters</service>
            <service>pneu_master/set_parameters</service>
            <service>pneu_master/set_parameters_atomically</service>
            <service>pneu_recorder/change_state</service>
            <service>pneu_recorder/describe_parameters</service>
            <service>pneu_recorder/get_available_states</service>
            <service>pneu_recorder/get_available_transitions</service>
            <service>pneu_recorder/get_parameter_types</service>
            <service>pneu_recorder/get_parameters</service>
            <service>pneu_recorder/get_state</service>
            <service>pneu_recorder/get_transition_graph</service>
            <service>pneu_recorder/get_type_description</service>
            <service>pneu_recorder/list_parameters</service>
            <service>pneu_recorder/set_parameters</service>
            <service>pneu_recorder/set_parameters_atomically</service>
            <service>pneu_slave/change_state</service>
            <service>pneu_slave/describe_parameters</service>
            <service>pneu_slave/get_available_states</service>
            <service>pneu_slave/get_available_transitions</service>
            <service>pneu_slave/get_parameter_types</service>
            <service>pneu_slave/get_parameters</service>
            <service>pneu_slave/get_state</service>
            <service>pneu_slave/get_transition_graph</service>
            <service>pneu_slave/get_type_description</service>
            <service>pneu_slave/list_parameters</service>
            <service>pneu_slave/set_parameters</service>
            <service>pneu_slave/set_parameters_atomically</service>
            <service>slave/enable</service>
          </services>
        </profile>
        <profile ns="/" node="pneu_host">
          <topics publish="ALLOW">
            <topic>parameter_events</topic>
            <topic>rosout</topic>
          </topics>
          <services request="ALLOW">
            <service>pneu_channel/change_state</service>
            <service>pneu_channel/describe_parameters</service>
            <service>pneu_channel/get_available_states</service>
            <service>pneu_channel/get_available_transitions</service>
            <service>pneu_channel/get_parameter_types</service>
            <service>pneu_channel/get_parameters</service>
            <service>pneu_channel/get_state</service>
            <service>pneu_channel/get_transition_graph</service>
            <service>pneu_channel/get_type_description</service>
            <service>pneu_channel/list_parameters</service>
            <service>pneu_channel/set_parameters</service>
            <service>pneu_channel/set_parameters_atomically</service>
            <service>pneu_master/change_state</service>
            <service>pneu_master/describe_parameters</service>
            <service>pneu_master/get_available_states</service>
            <service>pneu_master/get_available_transitions</service>
            <service>pneu_master/get_parameter_types</service>
            <service>pneu_master/get_parameters</service>
            <service>pneu_master/get_state</service>
            <service>pneu_master/get_transition_graph</service>
            <service>pneu_master/get_type_description</service>
            <service>pneu_master/list_parameters</service>
            <service>pneu_master/set_parameters</service>
            <service>pneu_master/set_parameters_atomically</service>
            <service>pneu_recorder/change_state</service>
            <service>pneu_recorder/describe_parameters</service>
            <service>pneu_recorder/get_available_states</service>
            <service>pneu_recorder/get_available_transitions</service>
            <service>pneu_recorder/get_parameter_types</service>
            <service>pneu_recorder/get_parameters</service>
            <service>pneu_recorder/get_state</service>
            <service>pneu_recorder/get_transition_graph</service>
            <service>pneu_recorder/get_type_description</service>
            <service>pneu_recorder/list_parameters</service>
            <service>pneu_recorder/set_parameters</service>
            <service>pneu_recorder/set_parameters_atomically</service>
            <service>pneu_slave/change_state</service>
            <service>pneu_slave/describe_parameters</service>
            <service>pneu_slave/get_available_states</service>
            <service>pneu_slave/get_available_transitions</service>
            <service>pneu_slave/get_parameter_types</service>
            <service>pneu_slave/get_parameters</service>
            <service>pneu_slave/get_state</service>
            <service>pneu_slave/get_transition_graph</service>
            <service>pneu_slave/get_type_description</service>
            <service>pneu_slave/list_parameters</service>
            <service>pneu_slave/set_parameters</service>
            <service>pneu_slave/set_parameters_atomically</service>
            <service>slave/enable</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
