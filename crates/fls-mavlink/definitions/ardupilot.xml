<?xml version="1.0"?>
<!--
  The MAVLink messages fls sends and reads, and every enum their fields name: a subset of
  ArduPilot's dialect (ardupilotmega.xml with its includes; pymavlink agrees on every id, field,
  CRC_EXTRA and enum value: tests/against_pymavlink.rs). Written by tools/subset.py:

    tools/subset.py DEFINITIONS_DIR ardupilotmega.xml OUT_DIR ATTITUDE AUTOPILOT_VERSION \
      BATTERY_STATUS COMMAND_ACK COMMAND_LONG EKF_STATUS_REPORT EXTENDED_SYS_STATE \
      GLOBAL_POSITION_INT GPS_GLOBAL_ORIGIN HEARTBEAT HOME_POSITION LOCAL_POSITION_NED ODOMETRY \
      PARAM_REQUEST_LIST PARAM_REQUEST_READ PARAM_SET PARAM_VALUE REQUEST_DATA_STREAM \
      SET_GPS_GLOBAL_ORIGIN SET_MODE SET_POSITION_TARGET_LOCAL_NED SIM_STATE STATUSTEXT \
      SYSTEM_TIME SYS_STATUS VISION_POSITION_ESTIMATE

  Names, ids, field types and order are the protocol's (they give each message its CRC_EXTRA);
  descriptions are left out. To speak another message, add its name to that command and rerun it.
-->
<mavlink>
  <version>3</version>
  <enums>
    <enum name="EKF_STATUS_FLAGS" bitmask="true">
      <entry value="1" name="EKF_ATTITUDE" />
      <entry value="2" name="EKF_VELOCITY_HORIZ" />
      <entry value="4" name="EKF_VELOCITY_VERT" />
      <entry value="8" name="EKF_POS_HORIZ_REL" />
      <entry value="16" name="EKF_POS_HORIZ_ABS" />
      <entry value="32" name="EKF_POS_VERT_ABS" />
      <entry value="64" name="EKF_POS_VERT_AGL" />
      <entry value="128" name="EKF_CONST_POS_MODE" />
      <entry value="256" name="EKF_PRED_POS_HORIZ_REL" />
      <entry value="512" name="EKF_PRED_POS_HORIZ_ABS" />
      <entry value="32768" name="EKF_GPS_GLITCHING" />
      <entry value="1024" name="EKF_UNINITIALIZED" />
    </enum>
    <enum name="MAV_AUTOPILOT">
      <entry value="0" name="MAV_AUTOPILOT_GENERIC" />
      <entry value="1" name="MAV_AUTOPILOT_RESERVED" />
      <entry value="2" name="MAV_AUTOPILOT_SLUGS" />
      <entry value="3" name="MAV_AUTOPILOT_ARDUPILOTMEGA" />
      <entry value="4" name="MAV_AUTOPILOT_OPENPILOT" />
      <entry value="5" name="MAV_AUTOPILOT_GENERIC_WAYPOINTS_ONLY" />
      <entry value="6" name="MAV_AUTOPILOT_GENERIC_WAYPOINTS_AND_SIMPLE_NAVIGATION_ONLY" />
      <entry value="7" name="MAV_AUTOPILOT_GENERIC_MISSION_FULL" />
      <entry value="8" name="MAV_AUTOPILOT_INVALID" />
      <entry value="9" name="MAV_AUTOPILOT_PPZ" />
      <entry value="10" name="MAV_AUTOPILOT_UDB" />
      <entry value="11" name="MAV_AUTOPILOT_FP" />
      <entry value="12" name="MAV_AUTOPILOT_PX4" />
      <entry value="13" name="MAV_AUTOPILOT_SMACCMPILOT" />
      <entry value="14" name="MAV_AUTOPILOT_AUTOQUAD" />
      <entry value="15" name="MAV_AUTOPILOT_ARMAZILA" />
      <entry value="16" name="MAV_AUTOPILOT_AEROB" />
      <entry value="17" name="MAV_AUTOPILOT_ASLUAV" />
      <entry value="18" name="MAV_AUTOPILOT_SMARTAP" />
      <entry value="19" name="MAV_AUTOPILOT_AIRRAILS" />
      <entry value="20" name="MAV_AUTOPILOT_REFLEX" />
    </enum>
    <enum name="MAV_BATTERY_CHARGE_STATE">
      <entry value="0" name="MAV_BATTERY_CHARGE_STATE_UNDEFINED" />
      <entry value="1" name="MAV_BATTERY_CHARGE_STATE_OK" />
      <entry value="2" name="MAV_BATTERY_CHARGE_STATE_LOW" />
      <entry value="3" name="MAV_BATTERY_CHARGE_STATE_CRITICAL" />
      <entry value="4" name="MAV_BATTERY_CHARGE_STATE_EMERGENCY" />
      <entry value="5" name="MAV_BATTERY_CHARGE_STATE_FAILED" />
      <entry value="6" name="MAV_BATTERY_CHARGE_STATE_UNHEALTHY" />
      <entry value="7" name="MAV_BATTERY_CHARGE_STATE_CHARGING" />
    </enum>
    <enum name="MAV_BATTERY_FAULT" bitmask="true">
      <entry value="1" name="MAV_BATTERY_FAULT_DEEP_DISCHARGE" />
      <entry value="2" name="MAV_BATTERY_FAULT_SPIKES" />
      <entry value="4" name="MAV_BATTERY_FAULT_CELL_FAIL" />
      <entry value="8" name="MAV_BATTERY_FAULT_OVER_CURRENT" />
      <entry value="16" name="MAV_BATTERY_FAULT_OVER_TEMPERATURE" />
      <entry value="32" name="MAV_BATTERY_FAULT_UNDER_TEMPERATURE" />
      <entry value="64" name="MAV_BATTERY_FAULT_INCOMPATIBLE_VOLTAGE" />
      <entry value="128" name="MAV_BATTERY_FAULT_INCOMPATIBLE_FIRMWARE" />
      <entry value="256" name="BATTERY_FAULT_INCOMPATIBLE_CELLS_CONFIGURATION" />
    </enum>
    <enum name="MAV_BATTERY_FUNCTION">
      <entry value="0" name="MAV_BATTERY_FUNCTION_UNKNOWN" />
      <entry value="1" name="MAV_BATTERY_FUNCTION_ALL" />
      <entry value="2" name="MAV_BATTERY_FUNCTION_PROPULSION" />
      <entry value="3" name="MAV_BATTERY_FUNCTION_AVIONICS" />
      <entry value="4" name="MAV_BATTERY_FUNCTION_PAYLOAD" />
    </enum>
    <enum name="MAV_BATTERY_MODE">
      <entry value="0" name="MAV_BATTERY_MODE_UNKNOWN" />
      <entry value="1" name="MAV_BATTERY_MODE_AUTO_DISCHARGING" />
      <entry value="2" name="MAV_BATTERY_MODE_HOT_SWAP" />
    </enum>
    <enum name="MAV_BATTERY_TYPE">
      <entry value="0" name="MAV_BATTERY_TYPE_UNKNOWN" />
      <entry value="1" name="MAV_BATTERY_TYPE_LIPO" />
      <entry value="2" name="MAV_BATTERY_TYPE_LIFE" />
      <entry value="3" name="MAV_BATTERY_TYPE_LION" />
      <entry value="4" name="MAV_BATTERY_TYPE_NIMH" />
    </enum>
    <enum name="MAV_CMD">
      <entry value="16" name="MAV_CMD_NAV_WAYPOINT" />
      <entry value="17" name="MAV_CMD_NAV_LOITER_UNLIM" />
      <entry value="18" name="MAV_CMD_NAV_LOITER_TURNS" />
      <entry value="19" name="MAV_CMD_NAV_LOITER_TIME" />
      <entry value="20" name="MAV_CMD_NAV_RETURN_TO_LAUNCH" />
      <entry value="21" name="MAV_CMD_NAV_LAND" />
      <entry value="22" name="MAV_CMD_NAV_TAKEOFF" />
      <entry value="23" name="MAV_CMD_NAV_LAND_LOCAL" />
      <entry value="24" name="MAV_CMD_NAV_TAKEOFF_LOCAL" />
      <entry value="25" name="MAV_CMD_NAV_FOLLOW" />
      <entry value="30" name="MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT" />
      <entry value="31" name="MAV_CMD_NAV_LOITER_TO_ALT" />
      <entry value="32" name="MAV_CMD_DO_FOLLOW" />
      <entry value="33" name="MAV_CMD_DO_FOLLOW_REPOSITION" />
      <entry value="34" name="MAV_CMD_DO_ORBIT" />
      <entry value="35" name="MAV_CMD_DO_FIGURE_EIGHT" />
      <entry value="36" name="MAV_CMD_NAV_ARC_WAYPOINT" />
      <entry value="80" name="MAV_CMD_NAV_ROI" />
      <entry value="81" name="MAV_CMD_NAV_PATHPLANNING" />
      <entry value="82" name="MAV_CMD_NAV_SPLINE_WAYPOINT" />
      <entry value="84" name="MAV_CMD_NAV_VTOL_TAKEOFF" />
      <entry value="85" name="MAV_CMD_NAV_VTOL_LAND" />
      <entry value="92" name="MAV_CMD_NAV_GUIDED_ENABLE" />
      <entry value="93" name="MAV_CMD_NAV_DELAY" />
      <entry value="94" name="MAV_CMD_NAV_PAYLOAD_PLACE" />
      <entry value="95" name="MAV_CMD_NAV_LAST" />
      <entry value="112" name="MAV_CMD_CONDITION_DELAY" />
      <entry value="113" name="MAV_CMD_CONDITION_CHANGE_ALT" />
      <entry value="114" name="MAV_CMD_CONDITION_DISTANCE" />
      <entry value="115" name="MAV_CMD_CONDITION_YAW" />
      <entry value="159" name="MAV_CMD_CONDITION_LAST" />
      <entry value="176" name="MAV_CMD_DO_SET_MODE" />
      <entry value="177" name="MAV_CMD_DO_JUMP" />
      <entry value="178" name="MAV_CMD_DO_CHANGE_SPEED" />
      <entry value="179" name="MAV_CMD_DO_SET_HOME" />
      <entry value="180" name="MAV_CMD_DO_SET_PARAMETER" />
      <entry value="181" name="MAV_CMD_DO_SET_RELAY" />
      <entry value="182" name="MAV_CMD_DO_REPEAT_RELAY" />
      <entry value="183" name="MAV_CMD_DO_SET_SERVO" />
      <entry value="184" name="MAV_CMD_DO_REPEAT_SERVO" />
      <entry value="185" name="MAV_CMD_DO_FLIGHTTERMINATION" />
      <entry value="186" name="MAV_CMD_DO_CHANGE_ALTITUDE" />
      <entry value="187" name="MAV_CMD_DO_SET_ACTUATOR" />
      <entry value="188" name="MAV_CMD_DO_RETURN_PATH_START" />
      <entry value="189" name="MAV_CMD_DO_LAND_START" />
      <entry value="190" name="MAV_CMD_DO_RALLY_LAND" />
      <entry value="191" name="MAV_CMD_DO_GO_AROUND" />
      <entry value="192" name="MAV_CMD_DO_REPOSITION" />
      <entry value="193" name="MAV_CMD_DO_PAUSE_CONTINUE" />
      <entry value="194" name="MAV_CMD_DO_SET_REVERSE" />
      <entry value="195" name="MAV_CMD_DO_SET_ROI_LOCATION" />
      <entry value="196" name="MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET" />
      <entry value="197" name="MAV_CMD_DO_SET_ROI_NONE" />
      <entry value="198" name="MAV_CMD_DO_SET_ROI_SYSID" />
      <entry value="200" name="MAV_CMD_DO_CONTROL_VIDEO" />
      <entry value="201" name="MAV_CMD_DO_SET_ROI" />
      <entry value="202" name="MAV_CMD_DO_DIGICAM_CONFIGURE" />
      <entry value="203" name="MAV_CMD_DO_DIGICAM_CONTROL" />
      <entry value="204" name="MAV_CMD_DO_MOUNT_CONFIGURE" />
      <entry value="205" name="MAV_CMD_DO_MOUNT_CONTROL" />
      <entry value="206" name="MAV_CMD_DO_SET_CAM_TRIGG_DIST" />
      <entry value="207" name="MAV_CMD_DO_FENCE_ENABLE" />
      <entry value="208" name="MAV_CMD_DO_PARACHUTE" />
      <entry value="209" name="MAV_CMD_DO_MOTOR_TEST" />
      <entry value="210" name="MAV_CMD_DO_INVERTED_FLIGHT" />
      <entry value="211" name="MAV_CMD_DO_GRIPPER" />
      <entry value="212" name="MAV_CMD_DO_AUTOTUNE_ENABLE" />
      <entry value="213" name="MAV_CMD_NAV_SET_YAW_SPEED" />
      <entry value="214" name="MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL" />
      <entry value="220" name="MAV_CMD_DO_MOUNT_CONTROL_QUAT" />
      <entry value="221" name="MAV_CMD_DO_GUIDED_MASTER" />
      <entry value="222" name="MAV_CMD_DO_GUIDED_LIMITS" />
      <entry value="223" name="MAV_CMD_DO_ENGINE_CONTROL" />
      <entry value="224" name="MAV_CMD_DO_SET_MISSION_CURRENT" />
      <entry value="240" name="MAV_CMD_DO_LAST" />
      <entry value="241" name="MAV_CMD_PREFLIGHT_CALIBRATION" />
      <entry value="242" name="MAV_CMD_PREFLIGHT_SET_SENSOR_OFFSETS" />
      <entry value="243" name="MAV_CMD_PREFLIGHT_UAVCAN" />
      <entry value="245" name="MAV_CMD_PREFLIGHT_STORAGE" />
      <entry value="246" name="MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN" />
      <entry value="252" name="MAV_CMD_OVERRIDE_GOTO" />
      <entry value="260" name="MAV_CMD_OBLIQUE_SURVEY" />
      <entry value="262" name="MAV_CMD_DO_SET_STANDARD_MODE" />
      <entry value="300" name="MAV_CMD_MISSION_START" />
      <entry value="310" name="MAV_CMD_ACTUATOR_TEST" />
      <entry value="311" name="MAV_CMD_CONFIGURE_ACTUATOR" />
      <entry value="400" name="MAV_CMD_COMPONENT_ARM_DISARM" />
      <entry value="401" name="MAV_CMD_RUN_PREARM_CHECKS" />
      <entry value="405" name="MAV_CMD_ILLUMINATOR_ON_OFF" />
      <entry value="406" name="MAV_CMD_DO_ILLUMINATOR_CONFIGURE" />
      <entry value="410" name="MAV_CMD_GET_HOME_POSITION" />
      <entry value="420" name="MAV_CMD_INJECT_FAILURE" />
      <entry value="500" name="MAV_CMD_START_RX_PAIR" />
      <entry value="510" name="MAV_CMD_GET_MESSAGE_INTERVAL" />
      <entry value="511" name="MAV_CMD_SET_MESSAGE_INTERVAL" />
      <entry value="512" name="MAV_CMD_REQUEST_MESSAGE" />
      <entry value="519" name="MAV_CMD_REQUEST_PROTOCOL_VERSION" />
      <entry value="520" name="MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES" />
      <entry value="521" name="MAV_CMD_REQUEST_CAMERA_INFORMATION" />
      <entry value="522" name="MAV_CMD_REQUEST_CAMERA_SETTINGS" />
      <entry value="525" name="MAV_CMD_REQUEST_STORAGE_INFORMATION" />
      <entry value="526" name="MAV_CMD_STORAGE_FORMAT" />
      <entry value="527" name="MAV_CMD_REQUEST_CAMERA_CAPTURE_STATUS" />
      <entry value="528" name="MAV_CMD_REQUEST_FLIGHT_INFORMATION" />
      <entry value="529" name="MAV_CMD_RESET_CAMERA_SETTINGS" />
      <entry value="530" name="MAV_CMD_SET_CAMERA_MODE" />
      <entry value="531" name="MAV_CMD_SET_CAMERA_ZOOM" />
      <entry value="532" name="MAV_CMD_SET_CAMERA_FOCUS" />
      <entry value="533" name="MAV_CMD_SET_STORAGE_USAGE" />
      <entry value="534" name="MAV_CMD_SET_CAMERA_SOURCE" />
      <entry value="600" name="MAV_CMD_JUMP_TAG" />
      <entry value="601" name="MAV_CMD_DO_JUMP_TAG" />
      <entry value="611" name="MAV_CMD_DO_SET_GLOBAL_ORIGIN" />
      <entry value="1000" name="MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW" />
      <entry value="1001" name="MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE" />
      <entry value="2000" name="MAV_CMD_IMAGE_START_CAPTURE" />
      <entry value="2001" name="MAV_CMD_IMAGE_STOP_CAPTURE" />
      <entry value="2002" name="MAV_CMD_REQUEST_CAMERA_IMAGE_CAPTURE" />
      <entry value="2003" name="MAV_CMD_DO_TRIGGER_CONTROL" />
      <entry value="2004" name="MAV_CMD_CAMERA_TRACK_POINT" />
      <entry value="2005" name="MAV_CMD_CAMERA_TRACK_RECTANGLE" />
      <entry value="2010" name="MAV_CMD_CAMERA_STOP_TRACKING" />
      <entry value="2500" name="MAV_CMD_VIDEO_START_CAPTURE" />
      <entry value="2501" name="MAV_CMD_VIDEO_STOP_CAPTURE" />
      <entry value="2502" name="MAV_CMD_VIDEO_START_STREAMING" />
      <entry value="2503" name="MAV_CMD_VIDEO_STOP_STREAMING" />
      <entry value="2504" name="MAV_CMD_REQUEST_VIDEO_STREAM_INFORMATION" />
      <entry value="2505" name="MAV_CMD_REQUEST_VIDEO_STREAM_STATUS" />
      <entry value="2510" name="MAV_CMD_LOGGING_START" />
      <entry value="2511" name="MAV_CMD_LOGGING_STOP" />
      <entry value="2520" name="MAV_CMD_AIRFRAME_CONFIGURATION" />
      <entry value="2600" name="MAV_CMD_CONTROL_HIGH_LATENCY" />
      <entry value="2800" name="MAV_CMD_PANORAMA_CREATE" />
      <entry value="3000" name="MAV_CMD_DO_VTOL_TRANSITION" />
      <entry value="3001" name="MAV_CMD_ARM_AUTHORIZATION_REQUEST" />
      <entry value="4000" name="MAV_CMD_SET_GUIDED_SUBMODE_STANDARD" />
      <entry value="4001" name="MAV_CMD_SET_GUIDED_SUBMODE_CIRCLE" />
      <entry value="4501" name="MAV_CMD_CONDITION_GATE" />
      <entry value="5000" name="MAV_CMD_NAV_FENCE_RETURN_POINT" />
      <entry value="5001" name="MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION" />
      <entry value="5002" name="MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION" />
      <entry value="5003" name="MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION" />
      <entry value="5004" name="MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION" />
      <entry value="5100" name="MAV_CMD_NAV_RALLY_POINT" />
      <entry value="5200" name="MAV_CMD_UAVCAN_GET_NODE_INFO" />
      <entry value="5300" name="MAV_CMD_DO_SET_SAFETY_SWITCH_STATE" />
      <entry value="10001" name="MAV_CMD_DO_ADSB_OUT_IDENT" />
      <entry value="30001" name="MAV_CMD_PAYLOAD_PREPARE_DEPLOY" />
      <entry value="30002" name="MAV_CMD_PAYLOAD_CONTROL_DEPLOY" />
      <entry value="42006" name="MAV_CMD_FIXED_MAG_CAL_YAW" />
      <entry value="42600" name="MAV_CMD_DO_WINCH" />
      <entry value="43000" name="MAV_CMD_GUIDED_CHANGE_SPEED" />
      <entry value="43001" name="MAV_CMD_GUIDED_CHANGE_ALTITUDE" />
      <entry value="43002" name="MAV_CMD_GUIDED_CHANGE_HEADING" />
      <entry value="43003" name="MAV_CMD_EXTERNAL_POSITION_ESTIMATE" />
      <entry value="31000" name="MAV_CMD_WAYPOINT_USER_1" />
      <entry value="31001" name="MAV_CMD_WAYPOINT_USER_2" />
      <entry value="31002" name="MAV_CMD_WAYPOINT_USER_3" />
      <entry value="31003" name="MAV_CMD_WAYPOINT_USER_4" />
      <entry value="31004" name="MAV_CMD_WAYPOINT_USER_5" />
      <entry value="31005" name="MAV_CMD_SPATIAL_USER_1" />
      <entry value="31006" name="MAV_CMD_SPATIAL_USER_2" />
      <entry value="31007" name="MAV_CMD_SPATIAL_USER_3" />
      <entry value="31008" name="MAV_CMD_SPATIAL_USER_4" />
      <entry value="31009" name="MAV_CMD_SPATIAL_USER_5" />
      <entry value="31010" name="MAV_CMD_USER_1" />
      <entry value="31011" name="MAV_CMD_USER_2" />
      <entry value="31012" name="MAV_CMD_USER_3" />
      <entry value="31013" name="MAV_CMD_USER_4" />
      <entry value="31014" name="MAV_CMD_USER_5" />
      <entry value="32000" name="MAV_CMD_CAN_FORWARD" />
      <entry value="10151" name="MAV_CMD_LOWEHEISER_SET_STATE" />
      <entry value="215" name="MAV_CMD_DO_SET_RESUME_REPEAT_DIST" />
      <entry value="216" name="MAV_CMD_DO_SPRAYER" />
      <entry value="217" name="MAV_CMD_DO_SEND_SCRIPT_MESSAGE" />
      <entry value="218" name="MAV_CMD_DO_AUX_FUNCTION" />
      <entry value="83" name="MAV_CMD_NAV_ALTITUDE_WAIT" />
      <entry value="42000" name="MAV_CMD_POWER_OFF_INITIATED" />
      <entry value="42001" name="MAV_CMD_SOLO_BTN_FLY_CLICK" />
      <entry value="42002" name="MAV_CMD_SOLO_BTN_FLY_HOLD" />
      <entry value="42003" name="MAV_CMD_SOLO_BTN_PAUSE_CLICK" />
      <entry value="42004" name="MAV_CMD_FIXED_MAG_CAL" />
      <entry value="42005" name="MAV_CMD_FIXED_MAG_CAL_FIELD" />
      <entry value="42007" name="MAV_CMD_SET_EKF_SOURCE_SET" />
      <entry value="42424" name="MAV_CMD_DO_START_MAG_CAL" />
      <entry value="42425" name="MAV_CMD_DO_ACCEPT_MAG_CAL" />
      <entry value="42426" name="MAV_CMD_DO_CANCEL_MAG_CAL" />
      <entry value="42429" name="MAV_CMD_ACCELCAL_VEHICLE_POS" />
      <entry value="42428" name="MAV_CMD_DO_SEND_BANNER" />
      <entry value="42427" name="MAV_CMD_SET_FACTORY_TEST_MODE" />
      <entry value="42501" name="MAV_CMD_GIMBAL_RESET" />
      <entry value="42502" name="MAV_CMD_GIMBAL_AXIS_CALIBRATION_STATUS" />
      <entry value="42503" name="MAV_CMD_GIMBAL_REQUEST_AXIS_CALIBRATION" />
      <entry value="42505" name="MAV_CMD_GIMBAL_FULL_RESET" />
      <entry value="42650" name="MAV_CMD_FLASH_BOOTLOADER" />
      <entry value="42651" name="MAV_CMD_BATTERY_RESET" />
      <entry value="42700" name="MAV_CMD_DEBUG_TRAP" />
      <entry value="42701" name="MAV_CMD_SCRIPTING" />
      <entry value="42702" name="MAV_CMD_NAV_SCRIPT_TIME" />
      <entry value="42703" name="MAV_CMD_NAV_ATTITUDE_TIME" />
      <entry value="43005" name="MAV_CMD_SET_HAGL" />
    </enum>
    <enum name="MAV_DATA_STREAM">
      <entry value="0" name="MAV_DATA_STREAM_ALL" />
      <entry value="1" name="MAV_DATA_STREAM_RAW_SENSORS" />
      <entry value="2" name="MAV_DATA_STREAM_EXTENDED_STATUS" />
      <entry value="3" name="MAV_DATA_STREAM_RC_CHANNELS" />
      <entry value="4" name="MAV_DATA_STREAM_RAW_CONTROLLER" />
      <entry value="6" name="MAV_DATA_STREAM_POSITION" />
      <entry value="10" name="MAV_DATA_STREAM_EXTRA1" />
      <entry value="11" name="MAV_DATA_STREAM_EXTRA2" />
      <entry value="12" name="MAV_DATA_STREAM_EXTRA3" />
    </enum>
    <enum name="MAV_ESTIMATOR_TYPE">
      <entry value="0" name="MAV_ESTIMATOR_TYPE_UNKNOWN" />
      <entry value="1" name="MAV_ESTIMATOR_TYPE_NAIVE" />
      <entry value="2" name="MAV_ESTIMATOR_TYPE_VISION" />
      <entry value="3" name="MAV_ESTIMATOR_TYPE_VIO" />
      <entry value="4" name="MAV_ESTIMATOR_TYPE_GPS" />
      <entry value="5" name="MAV_ESTIMATOR_TYPE_GPS_INS" />
      <entry value="6" name="MAV_ESTIMATOR_TYPE_MOCAP" />
      <entry value="7" name="MAV_ESTIMATOR_TYPE_LIDAR" />
      <entry value="8" name="MAV_ESTIMATOR_TYPE_AUTOPILOT" />
    </enum>
    <enum name="MAV_FRAME">
      <entry value="0" name="MAV_FRAME_GLOBAL" />
      <entry value="1" name="MAV_FRAME_LOCAL_NED" />
      <entry value="2" name="MAV_FRAME_MISSION" />
      <entry value="3" name="MAV_FRAME_GLOBAL_RELATIVE_ALT" />
      <entry value="4" name="MAV_FRAME_LOCAL_ENU" />
      <entry value="5" name="MAV_FRAME_GLOBAL_INT" />
      <entry value="6" name="MAV_FRAME_GLOBAL_RELATIVE_ALT_INT" />
      <entry value="7" name="MAV_FRAME_LOCAL_OFFSET_NED" />
      <entry value="8" name="MAV_FRAME_BODY_NED" />
      <entry value="9" name="MAV_FRAME_BODY_OFFSET_NED" />
      <entry value="10" name="MAV_FRAME_GLOBAL_TERRAIN_ALT" />
      <entry value="11" name="MAV_FRAME_GLOBAL_TERRAIN_ALT_INT" />
      <entry value="12" name="MAV_FRAME_BODY_FRD" />
      <entry value="13" name="MAV_FRAME_RESERVED_13" />
      <entry value="14" name="MAV_FRAME_RESERVED_14" />
      <entry value="15" name="MAV_FRAME_RESERVED_15" />
      <entry value="16" name="MAV_FRAME_RESERVED_16" />
      <entry value="17" name="MAV_FRAME_RESERVED_17" />
      <entry value="18" name="MAV_FRAME_RESERVED_18" />
      <entry value="19" name="MAV_FRAME_RESERVED_19" />
      <entry value="20" name="MAV_FRAME_LOCAL_FRD" />
      <entry value="21" name="MAV_FRAME_LOCAL_FLU" />
    </enum>
    <enum name="MAV_LANDED_STATE">
      <entry value="0" name="MAV_LANDED_STATE_UNDEFINED" />
      <entry value="1" name="MAV_LANDED_STATE_ON_GROUND" />
      <entry value="2" name="MAV_LANDED_STATE_IN_AIR" />
      <entry value="3" name="MAV_LANDED_STATE_TAKEOFF" />
      <entry value="4" name="MAV_LANDED_STATE_LANDING" />
    </enum>
    <enum name="MAV_MODE_FLAG" bitmask="true">
      <entry value="128" name="MAV_MODE_FLAG_SAFETY_ARMED" />
      <entry value="64" name="MAV_MODE_FLAG_MANUAL_INPUT_ENABLED" />
      <entry value="32" name="MAV_MODE_FLAG_HIL_ENABLED" />
      <entry value="16" name="MAV_MODE_FLAG_STABILIZE_ENABLED" />
      <entry value="8" name="MAV_MODE_FLAG_GUIDED_ENABLED" />
      <entry value="4" name="MAV_MODE_FLAG_AUTO_ENABLED" />
      <entry value="2" name="MAV_MODE_FLAG_TEST_ENABLED" />
      <entry value="1" name="MAV_MODE_FLAG_CUSTOM_MODE_ENABLED" />
    </enum>
    <enum name="MAV_PARAM_TYPE">
      <entry value="1" name="MAV_PARAM_TYPE_UINT8" />
      <entry value="2" name="MAV_PARAM_TYPE_INT8" />
      <entry value="3" name="MAV_PARAM_TYPE_UINT16" />
      <entry value="4" name="MAV_PARAM_TYPE_INT16" />
      <entry value="5" name="MAV_PARAM_TYPE_UINT32" />
      <entry value="6" name="MAV_PARAM_TYPE_INT32" />
      <entry value="7" name="MAV_PARAM_TYPE_UINT64" />
      <entry value="8" name="MAV_PARAM_TYPE_INT64" />
      <entry value="9" name="MAV_PARAM_TYPE_REAL32" />
      <entry value="10" name="MAV_PARAM_TYPE_REAL64" />
    </enum>
    <enum name="MAV_PROTOCOL_CAPABILITY" bitmask="true">
      <entry value="1" name="MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT" />
      <entry value="2" name="MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT" />
      <entry value="4" name="MAV_PROTOCOL_CAPABILITY_MISSION_INT" />
      <entry value="8" name="MAV_PROTOCOL_CAPABILITY_COMMAND_INT" />
      <entry value="16" name="MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE" />
      <entry value="32" name="MAV_PROTOCOL_CAPABILITY_FTP" />
      <entry value="64" name="MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET" />
      <entry value="128" name="MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED" />
      <entry value="256" name="MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT" />
      <entry value="512" name="MAV_PROTOCOL_CAPABILITY_TERRAIN" />
      <entry value="1024" name="MAV_PROTOCOL_CAPABILITY_RESERVED3" />
      <entry value="2048" name="MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION" />
      <entry value="4096" name="MAV_PROTOCOL_CAPABILITY_COMPASS_CALIBRATION" />
      <entry value="8192" name="MAV_PROTOCOL_CAPABILITY_MAVLINK2" />
      <entry value="16384" name="MAV_PROTOCOL_CAPABILITY_MISSION_FENCE" />
      <entry value="32768" name="MAV_PROTOCOL_CAPABILITY_MISSION_RALLY" />
      <entry value="65536" name="MAV_PROTOCOL_CAPABILITY_RESERVED2" />
      <entry value="131072" name="MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST" />
      <entry value="262144" name="MAV_PROTOCOL_CAPABILITY_COMPONENT_IMPLEMENTS_GIMBAL_MANAGER" />
      <entry value="524288" name="MAV_PROTOCOL_CAPABILITY_COMPONENT_ACCEPTS_GCS_CONTROL" />
      <entry value="1048576" name="MAV_PROTOCOL_CAPABILITY_GRIPPER" />
    </enum>
    <enum name="MAV_RESULT">
      <entry value="0" name="MAV_RESULT_ACCEPTED" />
      <entry value="1" name="MAV_RESULT_TEMPORARILY_REJECTED" />
      <entry value="2" name="MAV_RESULT_DENIED" />
      <entry value="3" name="MAV_RESULT_UNSUPPORTED" />
      <entry value="4" name="MAV_RESULT_FAILED" />
      <entry value="5" name="MAV_RESULT_IN_PROGRESS" />
      <entry value="6" name="MAV_RESULT_CANCELLED" />
      <entry value="7" name="MAV_RESULT_COMMAND_LONG_ONLY" />
      <entry value="8" name="MAV_RESULT_COMMAND_INT_ONLY" />
      <entry value="9" name="MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME" />
      <entry value="10" name="MAV_RESULT_NOT_IN_CONTROL" />
    </enum>
    <enum name="MAV_SEVERITY">
      <entry value="0" name="MAV_SEVERITY_EMERGENCY" />
      <entry value="1" name="MAV_SEVERITY_ALERT" />
      <entry value="2" name="MAV_SEVERITY_CRITICAL" />
      <entry value="3" name="MAV_SEVERITY_ERROR" />
      <entry value="4" name="MAV_SEVERITY_WARNING" />
      <entry value="5" name="MAV_SEVERITY_NOTICE" />
      <entry value="6" name="MAV_SEVERITY_INFO" />
      <entry value="7" name="MAV_SEVERITY_DEBUG" />
    </enum>
    <enum name="MAV_STATE">
      <entry value="0" name="MAV_STATE_UNINIT" />
      <entry value="1" name="MAV_STATE_BOOT" />
      <entry value="2" name="MAV_STATE_CALIBRATING" />
      <entry value="3" name="MAV_STATE_STANDBY" />
      <entry value="4" name="MAV_STATE_ACTIVE" />
      <entry value="5" name="MAV_STATE_CRITICAL" />
      <entry value="6" name="MAV_STATE_EMERGENCY" />
      <entry value="7" name="MAV_STATE_POWEROFF" />
      <entry value="8" name="MAV_STATE_FLIGHT_TERMINATION" />
    </enum>
    <enum name="MAV_SYS_STATUS_SENSOR" bitmask="true">
      <entry value="1" name="MAV_SYS_STATUS_SENSOR_3D_GYRO" />
      <entry value="2" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL" />
      <entry value="4" name="MAV_SYS_STATUS_SENSOR_3D_MAG" />
      <entry value="8" name="MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE" />
      <entry value="16" name="MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE" />
      <entry value="32" name="MAV_SYS_STATUS_SENSOR_GPS" />
      <entry value="64" name="MAV_SYS_STATUS_SENSOR_OPTICAL_FLOW" />
      <entry value="128" name="MAV_SYS_STATUS_SENSOR_VISION_POSITION" />
      <entry value="256" name="MAV_SYS_STATUS_SENSOR_LASER_POSITION" />
      <entry value="512" name="MAV_SYS_STATUS_SENSOR_EXTERNAL_GROUND_TRUTH" />
      <entry value="1024" name="MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL" />
      <entry value="2048" name="MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION" />
      <entry value="4096" name="MAV_SYS_STATUS_SENSOR_YAW_POSITION" />
      <entry value="8192" name="MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL" />
      <entry value="16384" name="MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL" />
      <entry value="32768" name="MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS" />
      <entry value="65536" name="MAV_SYS_STATUS_SENSOR_RC_RECEIVER" />
      <entry value="131072" name="MAV_SYS_STATUS_SENSOR_3D_GYRO2" />
      <entry value="262144" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL2" />
      <entry value="524288" name="MAV_SYS_STATUS_SENSOR_3D_MAG2" />
      <entry value="1048576" name="MAV_SYS_STATUS_GEOFENCE" />
      <entry value="2097152" name="MAV_SYS_STATUS_AHRS" />
      <entry value="4194304" name="MAV_SYS_STATUS_TERRAIN" />
      <entry value="8388608" name="MAV_SYS_STATUS_REVERSE_MOTOR" />
      <entry value="16777216" name="MAV_SYS_STATUS_LOGGING" />
      <entry value="33554432" name="MAV_SYS_STATUS_SENSOR_BATTERY" />
      <entry value="67108864" name="MAV_SYS_STATUS_SENSOR_PROXIMITY" />
      <entry value="134217728" name="MAV_SYS_STATUS_SENSOR_SATCOM" />
      <entry value="268435456" name="MAV_SYS_STATUS_PREARM_CHECK" />
      <entry value="536870912" name="MAV_SYS_STATUS_OBSTACLE_AVOIDANCE" />
      <entry value="1073741824" name="MAV_SYS_STATUS_SENSOR_PROPULSION" />
      <entry value="2147483648" name="MAV_SYS_STATUS_EXTENSION_USED" />
    </enum>
    <enum name="MAV_SYS_STATUS_SENSOR_EXTENDED" bitmask="true">
      <entry value="1" name="MAV_SYS_STATUS_RECOVERY_SYSTEM" />
      <entry value="2" name="MAV_SYS_STATUS_SENSOR_LEAK" />
      <entry value="4" name="MAV_SYS_STATUS_SENSOR_3D_GYRO3" />
      <entry value="8" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL3" />
      <entry value="16" name="MAV_SYS_STATUS_SENSOR_3D_GYRO4" />
      <entry value="32" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL4" />
    </enum>
    <enum name="MAV_TYPE">
      <entry value="0" name="MAV_TYPE_GENERIC" />
      <entry value="1" name="MAV_TYPE_FIXED_WING" />
      <entry value="2" name="MAV_TYPE_QUADROTOR" />
      <entry value="3" name="MAV_TYPE_COAXIAL" />
      <entry value="4" name="MAV_TYPE_HELICOPTER" />
      <entry value="5" name="MAV_TYPE_ANTENNA_TRACKER" />
      <entry value="6" name="MAV_TYPE_GCS" />
      <entry value="7" name="MAV_TYPE_AIRSHIP" />
      <entry value="8" name="MAV_TYPE_FREE_BALLOON" />
      <entry value="9" name="MAV_TYPE_ROCKET" />
      <entry value="10" name="MAV_TYPE_GROUND_ROVER" />
      <entry value="11" name="MAV_TYPE_SURFACE_BOAT" />
      <entry value="12" name="MAV_TYPE_SUBMARINE" />
      <entry value="13" name="MAV_TYPE_HEXAROTOR" />
      <entry value="14" name="MAV_TYPE_OCTOROTOR" />
      <entry value="15" name="MAV_TYPE_TRICOPTER" />
      <entry value="16" name="MAV_TYPE_FLAPPING_WING" />
      <entry value="17" name="MAV_TYPE_KITE" />
      <entry value="18" name="MAV_TYPE_ONBOARD_CONTROLLER" />
      <entry value="19" name="MAV_TYPE_VTOL_TAILSITTER_DUOROTOR" />
      <entry value="20" name="MAV_TYPE_VTOL_TAILSITTER_QUADROTOR" />
      <entry value="21" name="MAV_TYPE_VTOL_TILTROTOR" />
      <entry value="22" name="MAV_TYPE_VTOL_FIXEDROTOR" />
      <entry value="23" name="MAV_TYPE_VTOL_TAILSITTER" />
      <entry value="24" name="MAV_TYPE_VTOL_TILTWING" />
      <entry value="25" name="MAV_TYPE_VTOL_RESERVED5" />
      <entry value="26" name="MAV_TYPE_GIMBAL" />
      <entry value="27" name="MAV_TYPE_ADSB" />
      <entry value="28" name="MAV_TYPE_PARAFOIL" />
      <entry value="29" name="MAV_TYPE_DODECAROTOR" />
      <entry value="30" name="MAV_TYPE_CAMERA" />
      <entry value="31" name="MAV_TYPE_CHARGING_STATION" />
      <entry value="32" name="MAV_TYPE_FLARM" />
      <entry value="33" name="MAV_TYPE_SERVO" />
      <entry value="34" name="MAV_TYPE_ODID" />
      <entry value="35" name="MAV_TYPE_DECAROTOR" />
      <entry value="36" name="MAV_TYPE_BATTERY" />
      <entry value="37" name="MAV_TYPE_PARACHUTE" />
      <entry value="38" name="MAV_TYPE_LOG" />
      <entry value="39" name="MAV_TYPE_OSD" />
      <entry value="40" name="MAV_TYPE_IMU" />
      <entry value="41" name="MAV_TYPE_GPS" />
      <entry value="42" name="MAV_TYPE_WINCH" />
      <entry value="43" name="MAV_TYPE_GENERIC_MULTIROTOR" />
      <entry value="44" name="MAV_TYPE_ILLUMINATOR" />
      <entry value="45" name="MAV_TYPE_SPACECRAFT_ORBITER" />
      <entry value="46" name="MAV_TYPE_GROUND_QUADRUPED" />
      <entry value="47" name="MAV_TYPE_VTOL_GYRODYNE" />
      <entry value="48" name="MAV_TYPE_GRIPPER" />
      <entry value="49" name="MAV_TYPE_RADIO" />
    </enum>
    <enum name="MAV_VTOL_STATE">
      <entry value="0" name="MAV_VTOL_STATE_UNDEFINED" />
      <entry value="1" name="MAV_VTOL_STATE_TRANSITION_TO_FW" />
      <entry value="2" name="MAV_VTOL_STATE_TRANSITION_TO_MC" />
      <entry value="3" name="MAV_VTOL_STATE_MC" />
      <entry value="4" name="MAV_VTOL_STATE_FW" />
    </enum>
    <enum name="POSITION_TARGET_TYPEMASK" bitmask="true">
      <entry value="1" name="POSITION_TARGET_TYPEMASK_X_IGNORE" />
      <entry value="2" name="POSITION_TARGET_TYPEMASK_Y_IGNORE" />
      <entry value="4" name="POSITION_TARGET_TYPEMASK_Z_IGNORE" />
      <entry value="8" name="POSITION_TARGET_TYPEMASK_VX_IGNORE" />
      <entry value="16" name="POSITION_TARGET_TYPEMASK_VY_IGNORE" />
      <entry value="32" name="POSITION_TARGET_TYPEMASK_VZ_IGNORE" />
      <entry value="64" name="POSITION_TARGET_TYPEMASK_AX_IGNORE" />
      <entry value="128" name="POSITION_TARGET_TYPEMASK_AY_IGNORE" />
      <entry value="256" name="POSITION_TARGET_TYPEMASK_AZ_IGNORE" />
      <entry value="512" name="POSITION_TARGET_TYPEMASK_FORCE_SET" />
      <entry value="1024" name="POSITION_TARGET_TYPEMASK_YAW_IGNORE" />
      <entry value="2048" name="POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE" />
    </enum>
  </enums>
  <messages>
    <message id="0" name="HEARTBEAT">
      <field type="uint8_t" name="type" enum="MAV_TYPE" />
      <field type="uint8_t" name="autopilot" enum="MAV_AUTOPILOT" />
      <field type="uint8_t" name="base_mode" enum="MAV_MODE_FLAG" />
      <field type="uint32_t" name="custom_mode" />
      <field type="uint8_t" name="system_status" enum="MAV_STATE" />
      <field type="uint8_t_mavlink_version" name="mavlink_version" />
    </message>
    <message id="1" name="SYS_STATUS">
      <field type="uint32_t" name="onboard_control_sensors_present" enum="MAV_SYS_STATUS_SENSOR" />
      <field type="uint32_t" name="onboard_control_sensors_enabled" enum="MAV_SYS_STATUS_SENSOR" />
      <field type="uint32_t" name="onboard_control_sensors_health" enum="MAV_SYS_STATUS_SENSOR" />
      <field type="uint16_t" name="load" />
      <field type="uint16_t" name="voltage_battery" />
      <field type="int16_t" name="current_battery" />
      <field type="int8_t" name="battery_remaining" />
      <field type="uint16_t" name="drop_rate_comm" />
      <field type="uint16_t" name="errors_comm" />
      <field type="uint16_t" name="errors_count1" />
      <field type="uint16_t" name="errors_count2" />
      <field type="uint16_t" name="errors_count3" />
      <field type="uint16_t" name="errors_count4" />
      <extensions />
      <field type="uint32_t" name="onboard_control_sensors_present_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" />
      <field type="uint32_t" name="onboard_control_sensors_enabled_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" />
      <field type="uint32_t" name="onboard_control_sensors_health_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" />
    </message>
    <message id="2" name="SYSTEM_TIME">
      <field type="uint64_t" name="time_unix_usec" />
      <field type="uint32_t" name="time_boot_ms" />
    </message>
    <message id="11" name="SET_MODE">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="base_mode" enum="MAV_MODE_FLAG" />
      <field type="uint32_t" name="custom_mode" />
    </message>
    <message id="20" name="PARAM_REQUEST_READ">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
      <field type="char[16]" name="param_id" />
      <field type="int16_t" name="param_index" />
    </message>
    <message id="21" name="PARAM_REQUEST_LIST">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
    </message>
    <message id="22" name="PARAM_VALUE">
      <field type="char[16]" name="param_id" />
      <field type="float" name="param_value" />
      <field type="uint8_t" name="param_type" enum="MAV_PARAM_TYPE" />
      <field type="uint16_t" name="param_count" />
      <field type="uint16_t" name="param_index" />
    </message>
    <message id="23" name="PARAM_SET">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
      <field type="char[16]" name="param_id" />
      <field type="float" name="param_value" />
      <field type="uint8_t" name="param_type" enum="MAV_PARAM_TYPE" />
    </message>
    <message id="30" name="ATTITUDE">
      <field type="uint32_t" name="time_boot_ms" />
      <field type="float" name="roll" />
      <field type="float" name="pitch" />
      <field type="float" name="yaw" />
      <field type="float" name="rollspeed" />
      <field type="float" name="pitchspeed" />
      <field type="float" name="yawspeed" />
    </message>
    <message id="32" name="LOCAL_POSITION_NED">
      <field type="uint32_t" name="time_boot_ms" />
      <field type="float" name="x" />
      <field type="float" name="y" />
      <field type="float" name="z" />
      <field type="float" name="vx" />
      <field type="float" name="vy" />
      <field type="float" name="vz" />
    </message>
    <message id="33" name="GLOBAL_POSITION_INT">
      <field type="uint32_t" name="time_boot_ms" />
      <field type="int32_t" name="lat" />
      <field type="int32_t" name="lon" />
      <field type="int32_t" name="alt" />
      <field type="int32_t" name="relative_alt" />
      <field type="int16_t" name="vx" />
      <field type="int16_t" name="vy" />
      <field type="int16_t" name="vz" />
      <field type="uint16_t" name="hdg" />
    </message>
    <message id="48" name="SET_GPS_GLOBAL_ORIGIN">
      <field type="uint8_t" name="target_system" />
      <field type="int32_t" name="latitude" />
      <field type="int32_t" name="longitude" />
      <field type="int32_t" name="altitude" />
      <extensions />
      <field type="uint64_t" name="time_usec" />
    </message>
    <message id="49" name="GPS_GLOBAL_ORIGIN">
      <field type="int32_t" name="latitude" />
      <field type="int32_t" name="longitude" />
      <field type="int32_t" name="altitude" />
      <extensions />
      <field type="uint64_t" name="time_usec" />
    </message>
    <message id="66" name="REQUEST_DATA_STREAM">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
      <field type="uint8_t" name="req_stream_id" enum="MAV_DATA_STREAM" />
      <field type="uint16_t" name="req_message_rate" />
      <field type="uint8_t" name="start_stop" />
    </message>
    <message id="76" name="COMMAND_LONG">
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
      <field type="uint16_t" name="command" enum="MAV_CMD" />
      <field type="uint8_t" name="confirmation" />
      <field type="float" name="param1" />
      <field type="float" name="param2" />
      <field type="float" name="param3" />
      <field type="float" name="param4" />
      <field type="float" name="param5" />
      <field type="float" name="param6" />
      <field type="float" name="param7" />
    </message>
    <message id="77" name="COMMAND_ACK">
      <field type="uint16_t" name="command" enum="MAV_CMD" />
      <field type="uint8_t" name="result" enum="MAV_RESULT" />
      <extensions />
      <field type="uint8_t" name="progress" />
      <field type="int32_t" name="result_param2" />
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
    </message>
    <message id="84" name="SET_POSITION_TARGET_LOCAL_NED">
      <field type="uint32_t" name="time_boot_ms" />
      <field type="uint8_t" name="target_system" />
      <field type="uint8_t" name="target_component" />
      <field type="uint8_t" name="coordinate_frame" enum="MAV_FRAME" />
      <field type="uint16_t" name="type_mask" enum="POSITION_TARGET_TYPEMASK" />
      <field type="float" name="x" />
      <field type="float" name="y" />
      <field type="float" name="z" />
      <field type="float" name="vx" />
      <field type="float" name="vy" />
      <field type="float" name="vz" />
      <field type="float" name="afx" />
      <field type="float" name="afy" />
      <field type="float" name="afz" />
      <field type="float" name="yaw" />
      <field type="float" name="yaw_rate" />
    </message>
    <message id="102" name="VISION_POSITION_ESTIMATE">
      <field type="uint64_t" name="usec" />
      <field type="float" name="x" />
      <field type="float" name="y" />
      <field type="float" name="z" />
      <field type="float" name="roll" />
      <field type="float" name="pitch" />
      <field type="float" name="yaw" />
      <extensions />
      <field type="float[21]" name="covariance" />
      <field type="uint8_t" name="reset_counter" />
    </message>
    <message id="108" name="SIM_STATE">
      <field type="float" name="q1" />
      <field type="float" name="q2" />
      <field type="float" name="q3" />
      <field type="float" name="q4" />
      <field type="float" name="roll" />
      <field type="float" name="pitch" />
      <field type="float" name="yaw" />
      <field type="float" name="xacc" />
      <field type="float" name="yacc" />
      <field type="float" name="zacc" />
      <field type="float" name="xgyro" />
      <field type="float" name="ygyro" />
      <field type="float" name="zgyro" />
      <field type="float" name="lat" />
      <field type="float" name="lon" />
      <field type="float" name="alt" />
      <field type="float" name="std_dev_horz" />
      <field type="float" name="std_dev_vert" />
      <field type="float" name="vn" />
      <field type="float" name="ve" />
      <field type="float" name="vd" />
      <extensions />
      <field type="int32_t" name="lat_int" />
      <field type="int32_t" name="lon_int" />
    </message>
    <message id="147" name="BATTERY_STATUS">
      <field type="uint8_t" name="id" />
      <field type="uint8_t" name="battery_function" enum="MAV_BATTERY_FUNCTION" />
      <field type="uint8_t" name="type" enum="MAV_BATTERY_TYPE" />
      <field type="int16_t" name="temperature" />
      <field type="uint16_t[10]" name="voltages" />
      <field type="int16_t" name="current_battery" />
      <field type="int32_t" name="current_consumed" />
      <field type="int32_t" name="energy_consumed" />
      <field type="int8_t" name="battery_remaining" />
      <extensions />
      <field type="int32_t" name="time_remaining" />
      <field type="uint8_t" name="charge_state" enum="MAV_BATTERY_CHARGE_STATE" />
      <field type="uint16_t[4]" name="voltages_ext" />
      <field type="uint8_t" name="mode" enum="MAV_BATTERY_MODE" />
      <field type="uint32_t" name="fault_bitmask" enum="MAV_BATTERY_FAULT" />
    </message>
    <message id="148" name="AUTOPILOT_VERSION">
      <field type="uint64_t" name="capabilities" enum="MAV_PROTOCOL_CAPABILITY" />
      <field type="uint32_t" name="flight_sw_version" />
      <field type="uint32_t" name="middleware_sw_version" />
      <field type="uint32_t" name="os_sw_version" />
      <field type="uint32_t" name="board_version" />
      <field type="uint8_t[8]" name="flight_custom_version" />
      <field type="uint8_t[8]" name="middleware_custom_version" />
      <field type="uint8_t[8]" name="os_custom_version" />
      <field type="uint16_t" name="vendor_id" />
      <field type="uint16_t" name="product_id" />
      <field type="uint64_t" name="uid" />
      <extensions />
      <field type="uint8_t[18]" name="uid2" />
    </message>
    <message id="193" name="EKF_STATUS_REPORT">
      <field type="uint16_t" name="flags" enum="EKF_STATUS_FLAGS" />
      <field type="float" name="velocity_variance" />
      <field type="float" name="pos_horiz_variance" />
      <field type="float" name="pos_vert_variance" />
      <field type="float" name="compass_variance" />
      <field type="float" name="terrain_alt_variance" />
      <extensions />
      <field type="float" name="airspeed_variance" />
    </message>
    <message id="242" name="HOME_POSITION">
      <field type="int32_t" name="latitude" />
      <field type="int32_t" name="longitude" />
      <field type="int32_t" name="altitude" />
      <field type="float" name="x" />
      <field type="float" name="y" />
      <field type="float" name="z" />
      <field type="float[4]" name="q" />
      <field type="float" name="approach_x" />
      <field type="float" name="approach_y" />
      <field type="float" name="approach_z" />
      <extensions />
      <field type="uint64_t" name="time_usec" />
    </message>
    <message id="245" name="EXTENDED_SYS_STATE">
      <field type="uint8_t" name="vtol_state" enum="MAV_VTOL_STATE" />
      <field type="uint8_t" name="landed_state" enum="MAV_LANDED_STATE" />
    </message>
    <message id="253" name="STATUSTEXT">
      <field type="uint8_t" name="severity" enum="MAV_SEVERITY" />
      <field type="char[50]" name="text" />
      <extensions />
      <field type="uint16_t" name="id" />
      <field type="uint8_t" name="chunk_seq" />
    </message>
    <message id="331" name="ODOMETRY">
      <field type="uint64_t" name="time_usec" />
      <field type="uint8_t" name="frame_id" enum="MAV_FRAME" />
      <field type="uint8_t" name="child_frame_id" enum="MAV_FRAME" />
      <field type="float" name="x" />
      <field type="float" name="y" />
      <field type="float" name="z" />
      <field type="float[4]" name="q" />
      <field type="float" name="vx" />
      <field type="float" name="vy" />
      <field type="float" name="vz" />
      <field type="float" name="rollspeed" />
      <field type="float" name="pitchspeed" />
      <field type="float" name="yawspeed" />
      <field type="float[21]" name="pose_covariance" />
      <field type="float[21]" name="velocity_covariance" />
      <extensions />
      <field type="uint8_t" name="reset_counter" />
      <field type="uint8_t" name="estimator_type" enum="MAV_ESTIMATOR_TYPE" />
      <field type="int8_t" name="quality" />
    </message>
  </messages>
</mavlink>
