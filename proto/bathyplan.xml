<?xml version="1.0"?>
<!-- bathyplan MAVLink dialect.
     The standard messages and enums are a subset of common.xml of the MAVLink project
     (github.com/mavlink/mavlink, with the minimal.xml and standard.xml it includes), in the
     version pymavlink 2.4.50 generates its common dialect from. From there come only the wire
     facts: message ids and names, field names, types, order and extension markers, enum
     names and values, units and enum attributes of fields, and the indexes, labels and ranges
     of the MAV_CMD params; MAV_CMD is cut to the commands a survey mission uses. So the CRC
     extras and layouts are those of pymavlink's common dialect (tests/it/link.rs and
     tests/it/proto.rs check it against pymavlink). Every description is our own, written for
     bathyplan. Our own messages live in the free id range 45100-45199. -->
<mavlink>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <enum name="GPS_FIX_TYPE">
      <description>Quality of a GNSS fix.</description>
      <entry value="0" name="GPS_FIX_TYPE_NO_GPS">
        <description>No receiver.</description>
      </entry>
      <entry value="1" name="GPS_FIX_TYPE_NO_FIX">
        <description>Receiver present, no fix yet.</description>
      </entry>
      <entry value="2" name="GPS_FIX_TYPE_2D_FIX">
        <description>Horizontal fix only.</description>
      </entry>
      <entry value="3" name="GPS_FIX_TYPE_3D_FIX">
        <description>Horizontal and vertical fix.</description>
      </entry>
      <entry value="4" name="GPS_FIX_TYPE_DGPS">
        <description>3D fix with differential or SBAS corrections.</description>
      </entry>
      <entry value="5" name="GPS_FIX_TYPE_RTK_FLOAT">
        <description>3D fix, RTK with float ambiguities.</description>
      </entry>
      <entry value="6" name="GPS_FIX_TYPE_RTK_FIXED">
        <description>3D fix, RTK with fixed ambiguities.</description>
      </entry>
      <entry value="7" name="GPS_FIX_TYPE_STATIC">
        <description>Receiver held static (e.g. a base station).</description>
      </entry>
      <entry value="8" name="GPS_FIX_TYPE_PPP">
        <description>3D fix by precise point positioning.</description>
      </entry>
    </enum>
    <enum name="MAV_AUTOPILOT">
      <description>Which autopilot software a component runs.</description>
      <entry value="0" name="MAV_AUTOPILOT_GENERIC">
        <description>An autopilot that follows no specific flight stack.</description>
      </entry>
      <entry value="1" name="MAV_AUTOPILOT_RESERVED">
        <description>Not assigned.</description>
      </entry>
      <entry value="2" name="MAV_AUTOPILOT_SLUGS" />
      <entry value="3" name="MAV_AUTOPILOT_ARDUPILOTMEGA">
        <description>ArduPilot (ArduSub on our vehicle).</description>
      </entry>
      <entry value="4" name="MAV_AUTOPILOT_OPENPILOT" />
      <entry value="5" name="MAV_AUTOPILOT_GENERIC_WAYPOINTS_ONLY">
        <description>Generic autopilot that flies waypoints and nothing more.</description>
      </entry>
      <entry value="6" name="MAV_AUTOPILOT_GENERIC_WAYPOINTS_AND_SIMPLE_NAVIGATION_ONLY">
        <description>Generic autopilot with waypoints and a few simple navigation commands.</description>
      </entry>
      <entry value="7" name="MAV_AUTOPILOT_GENERIC_MISSION_FULL">
        <description>Generic autopilot that takes every mission command.</description>
      </entry>
      <entry value="8" name="MAV_AUTOPILOT_INVALID">
        <description>Not an autopilot: an operator station, a companion computer such as ours, a sensor.</description>
      </entry>
      <entry value="9" name="MAV_AUTOPILOT_PPZ">
        <description>Paparazzi.</description>
      </entry>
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
    <enum name="MAV_CMD">
      <description>Commands, sent in COMMAND_LONG or stored as mission items; only those a survey mission uses are listed. Params 5-7 are x/lat, y/lon, z of a mission item.</description>
      <entry value="16" name="MAV_CMD_NAV_WAYPOINT" hasLocation="true" isDestination="true">
        <description>Go to a point (mission item).</description>
        <param index="1" label="Hold" units="s" minValue="0">How long to wait at the point.</param>
        <param index="2" label="Accept Radius" units="m" minValue="0">Distance at which the point counts as reached.</param>
        <param index="3" label="Pass Radius" units="m">Pass-by distance (0: through the point; sign gives the side).</param>
        <param index="4" label="Yaw" units="deg">Heading at the point (NaN: autopilot chooses).</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude of the point (negative below the surface).</param>
      </entry>
      <entry value="17" name="MAV_CMD_NAV_LOITER_UNLIM" hasLocation="true" isDestination="true">
        <description>Hold at a point until told otherwise.</description>
        <param index="1">Unused.</param>
        <param index="2">Unused.</param>
        <param index="3" label="Radius" units="m">Circle radius (sign gives the direction).</param>
        <param index="4" label="Yaw" units="deg">Heading while holding (NaN: autopilot chooses).</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude of the point.</param>
      </entry>
      <entry value="19" name="MAV_CMD_NAV_LOITER_TIME" hasLocation="true" isDestination="true">
        <description>Hold at a point for a given time.</description>
        <param index="1" label="Time" units="s" minValue="0">How long to hold.</param>
        <param index="2">Unused.</param>
        <param index="3" label="Radius" units="m">Circle radius (sign gives the direction).</param>
        <param index="4">Heading while holding, or exit point for vehicles that must keep moving (NaN: autopilot chooses).</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude of the point.</param>
      </entry>
      <entry value="20" name="MAV_CMD_NAV_RETURN_TO_LAUNCH" hasLocation="false" isDestination="false">
        <description>Go back home.</description>
        <param index="1">Unused.</param>
        <param index="2">Unused.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="21" name="MAV_CMD_NAV_LAND" hasLocation="true" isDestination="true">
        <description>Land (surface) at a point.</description>
        <param index="1" label="Abort Alt" units="m">Altitude to climb to on an aborted landing (0: default).</param>
        <param index="2" label="Land Mode" enum="PRECISION_LAND_MODE">Precision landing mode.</param>
        <param index="3">Unused.</param>
        <param index="4" label="Yaw Angle" units="deg">Heading on landing (NaN: autopilot chooses).</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude of the ground there, in the item's frame.</param>
      </entry>
      <entry value="22" name="MAV_CMD_NAV_TAKEOFF" hasLocation="true" isDestination="true">
        <description>Take off (leave the launch point) in the configured takeoff mode.</description>
        <param index="1" label="Pitch" units="deg">Pitch for the climb.</param>
        <param index="2">Unused.</param>
        <param index="3" label="Flags" enum="NAV_TAKEOFF_FLAGS">Takeoff option bits.</param>
        <param index="4" label="Yaw" units="deg">Heading for the climb (NaN: autopilot chooses).</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude to reach.</param>
      </entry>
      <entry value="82" name="MAV_CMD_NAV_SPLINE_WAYPOINT" hasLocation="true" isDestination="true">
        <description>Go to a point along a smooth curve.</description>
        <param index="1" label="Hold" units="s" minValue="0">How long to wait at the point.</param>
        <param index="2">Unused.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5" label="Latitude/X">Latitude or local x of the point.</param>
        <param index="6" label="Longitude/Y">Longitude or local y of the point.</param>
        <param index="7" label="Altitude/Z">Altitude or local z of the point.</param>
      </entry>
      <entry value="93" name="MAV_CMD_NAV_DELAY" hasLocation="false" isDestination="false">
        <description>Wait before the next navigation item: a duration, or until a UTC time of day.</description>
        <param index="1" label="Delay" units="s" minValue="-1" increment="1">Wait time (-1: wait for the time of day in params 2-4).</param>
        <param index="2" label="Hour" minValue="-1" maxValue="23" increment="1">UTC hour (-1: any).</param>
        <param index="3" label="Minute" minValue="-1" maxValue="59" increment="1">UTC minute (-1: any).</param>
        <param index="4" label="Second" minValue="-1" maxValue="59" increment="1">UTC second (-1: any).</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="112" name="MAV_CMD_CONDITION_DELAY" hasLocation="false" isDestination="false">
        <description>Hold the mission for a time before the next item.</description>
        <param index="1" label="Delay" units="s" minValue="0">Wait time.</param>
        <param index="2">Unused.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="176" name="MAV_CMD_DO_SET_MODE" hasLocation="false" isDestination="false">
        <description>Switch the vehicle mode.</description>
        <param index="1" label="Mode" enum="MAV_MODE_FLAG">Base mode bits.</param>
        <param index="2" label="Custom Mode">Autopilot-specific mode, used when the custom-mode bit is set in param 1.</param>
        <param index="3" label="Custom Submode">Autopilot-specific sub-mode.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="177" name="MAV_CMD_DO_JUMP" hasLocation="false" isDestination="false">
        <description>Continue at another mission item, a given number of times.</description>
        <param index="1" label="Number" minValue="0" increment="1">Mission item to continue at.</param>
        <param index="2" label="Repeat" minValue="0" increment="1">How many times to jump.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="178" name="MAV_CMD_DO_CHANGE_SPEED" hasLocation="false" isDestination="false">
        <description>Change the speed or throttle target until changed again.</description>
        <param index="1" label="Speed Type" enum="SPEED_TYPE">Which speed param 2 sets.</param>
        <param index="2" label="Speed" units="m/s" minValue="-2">Speed target (-1: keep, -2: back to default).</param>
        <param index="3" label="Throttle" units="%" minValue="-2">Throttle target (-1: keep, -2: back to default).</param>
        <param index="4" reserved="true" default="0" />
        <param index="5" reserved="true" default="0" />
        <param index="6" reserved="true" default="0" />
        <param index="7" reserved="true" default="0" />
      </entry>
      <entry value="179" name="MAV_CMD_DO_SET_HOME" hasLocation="true" isDestination="false">
        <description>Set the home position, here or at a given point.</description>
        <param index="1" label="Use Current" enum="MAV_BOOL">Use where the vehicle is now (1) or the point given (0).</param>
        <param index="2">Unused.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5" label="Latitude">Latitude of the point.</param>
        <param index="6" label="Longitude">Longitude of the point.</param>
        <param index="7" label="Altitude" units="m">Altitude of the point.</param>
      </entry>
      <entry value="181" name="MAV_CMD_DO_SET_RELAY" hasLocation="false" isDestination="false">
        <description>Switch a relay.</description>
        <param index="1" label="Instance" minValue="0" increment="1">Which relay.</param>
        <param index="2" label="Setting" minValue="0" increment="1">State to set (0 off, 1 on).</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="183" name="MAV_CMD_DO_SET_SERVO" hasLocation="false" isDestination="false">
        <description>Set a servo output.</description>
        <param index="1" label="Instance" minValue="0" increment="1">Which servo output.</param>
        <param index="2" label="PWM" units="us" minValue="0" increment="1">Pulse width to output.</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="224" name="MAV_CMD_DO_SET_MISSION_CURRENT" hasLocation="false" isDestination="false">
        <description>Make a mission item the current one; the vehicle answers with MISSION_CURRENT.</description>
        <param index="1" label="Number" minValue="-1" increment="1">Item to make current (-1: keep the current item).</param>
        <param index="2" label="Reset Mission" enum="MAV_BOOL">Also reset jump counters and a finished mission (1) or not (0).</param>
        <param index="3">Unused.</param>
        <param index="4">Unused.</param>
        <param index="5">Unused.</param>
        <param index="6">Unused.</param>
        <param index="7">Unused.</param>
      </entry>
      <entry value="246" name="MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN" hasLocation="false" isDestination="false">
        <description>Reboot or shut down parts of the system.</description>
        <param index="1" label="Autopilot" enum="REBOOT_SHUTDOWN_ACTION">What the autopilot should do.</param>
        <param index="2" label="Companion" enum="REBOOT_SHUTDOWN_ACTION">What the companion computer should do.</param>
        <param index="3" label="Component Action" enum="REBOOT_SHUTDOWN_ACTION">What the component in param 4 should do.</param>
        <param index="4" label="Component ID" minValue="0" maxValue="255" increment="1">Component for param 3 (0: all).</param>
        <param index="5">Reserved, 0.</param>
        <param index="6" label="Conditions" enum="REBOOT_SHUTDOWN_CONDITIONS">When the action is allowed.</param>
        <param index="7">Reserved (draft: device id).</param>
      </entry>
      
      <entry value="300" name="MAV_CMD_MISSION_START" hasLocation="false" isDestination="false">
        <description>Start flying the mission.</description>
        <param index="1" label="First Item" minValue="0" increment="1">First item to fly.</param>
        <param index="2" label="Last Item" minValue="0" increment="1">Last item to fly.</param>
      </entry>
      <entry value="400" name="MAV_CMD_COMPONENT_ARM_DISARM" hasLocation="false" isDestination="false">
        <description>Arm or disarm.</description>
        <param index="1" label="Arm" enum="MAV_BOOL">1 to arm, 0 to disarm.</param>
        <param index="2" label="Force" minValue="0" maxValue="21196" increment="21196">21196 overrides the safety checks; 0 does not.</param>
      </entry>
      <entry value="511" name="MAV_CMD_SET_MESSAGE_INTERVAL" hasLocation="false" isDestination="false">
        <description>Set how often a message is streamed.</description>
        <param index="1" label="Message ID" minValue="0" maxValue="16777215" increment="1">Id of the message.</param>
        <param index="2" label="Interval" units="us" minValue="-1" increment="1">Time between messages (-1: stop, 0: default rate).</param>
        <param index="7" label="Response Target" minValue="0" maxValue="2" increment="1">Where to send the stream: 0 default, 1 the requester, 2 broadcast.</param>
      </entry>
      <entry value="512" name="MAV_CMD_REQUEST_MESSAGE" hasLocation="false" isDestination="false">
        <description>Ask for one instance of a message.</description>
        <param index="1" label="Message ID" minValue="0" maxValue="16777215" increment="1">Id of the message.</param>
        <param index="2" label="Req Param 1">Message-specific argument (e.g. an index), else 0.</param>
        <param index="3" label="Req Param 2">Message-specific argument, else 0.</param>
        <param index="4" label="Req Param 3">Message-specific argument, else 0.</param>
        <param index="5" label="Req Param 4">Message-specific argument, else 0.</param>
        <param index="6" label="Req Param 5">Message-specific argument, else 0.</param>
        <param index="7" label="Response Target" minValue="0" maxValue="2" increment="1">Where to send it: 0 default, 1 the requester, 2 broadcast.</param>
      </entry>
      </enum>
    <enum name="MAV_FRAME">
      <description>Reference frame of a position. GLOBAL: WGS84 latitude/longitude; INT: degrees scaled by 1e7 in integer fields; LOCAL: origin fixed to the earth; BODY or OFFSET: origin moves with the vehicle.</description>
      <entry value="0" name="MAV_FRAME_GLOBAL">
        <description>WGS84 latitude/longitude, altitude above mean sea level.</description>
      </entry>
      <entry value="1" name="MAV_FRAME_LOCAL_NED">
        <description>Earth-fixed origin; x north, y east, z down.</description>
      </entry>
      <entry value="2" name="MAV_FRAME_MISSION">
        <description>No position: the item is a command.</description>
      </entry>
      <entry value="3" name="MAV_FRAME_GLOBAL_RELATIVE_ALT">
        <description>WGS84 latitude/longitude, altitude above home.</description>
      </entry>
      <entry value="4" name="MAV_FRAME_LOCAL_ENU">
        <description>Earth-fixed origin; x east, y north, z up.</description>
      </entry>
      <entry value="5" name="MAV_FRAME_GLOBAL_INT">
        <superseded since="2024-03" replaced_by="MAV_FRAME_GLOBAL" />
        <description>As MAV_FRAME_GLOBAL, in scaled integers.</description>
      </entry>
      <entry value="6" name="MAV_FRAME_GLOBAL_RELATIVE_ALT_INT">
        <superseded since="2024-03" replaced_by="MAV_FRAME_GLOBAL_RELATIVE_ALT" />
        <description>As MAV_FRAME_GLOBAL_RELATIVE_ALT, in scaled integers.</description>
      </entry>
      <entry value="7" name="MAV_FRAME_LOCAL_OFFSET_NED">
        <description>Origin moves with the vehicle; x north, y east, z down.</description>
      </entry>
      <entry value="8" name="MAV_FRAME_BODY_NED">
        <superseded since="2019-08" replaced_by="MAV_FRAME_BODY_FRD" />
        <description>Positions as MAV_FRAME_LOCAL_NED, velocities as MAV_FRAME_BODY_FRD.</description>
      </entry>
      <entry value="9" name="MAV_FRAME_BODY_OFFSET_NED">
        <superseded since="2019-08" replaced_by="MAV_FRAME_BODY_FRD" />
        <description>Old name for MAV_FRAME_BODY_FRD.</description>
      </entry>
      <entry value="10" name="MAV_FRAME_GLOBAL_TERRAIN_ALT">
        <description>WGS84 latitude/longitude, altitude above the ground below.</description>
      </entry>
      <entry value="11" name="MAV_FRAME_GLOBAL_TERRAIN_ALT_INT">
        <superseded since="2024-03" replaced_by="MAV_FRAME_GLOBAL_TERRAIN_ALT" />
        <description>As MAV_FRAME_GLOBAL_TERRAIN_ALT, in scaled integers.</description>
      </entry>
      <entry value="12" name="MAV_FRAME_BODY_FRD">
        <description>Origin and axes move with the vehicle; x forward, y right, z down.</description>
      </entry>
      <entry value="13" name="MAV_FRAME_RESERVED_13">
        <deprecated since="2019-04" replaced_by="" />
        <description>Retired (was a body frame, z up).</description>
      </entry>
      <entry value="14" name="MAV_FRAME_RESERVED_14">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FRD" />
        <description>Retired (was a motion-capture frame, z down).</description>
      </entry>
      <entry value="15" name="MAV_FRAME_RESERVED_15">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FLU" />
        <description>Retired (was a motion-capture frame, z up).</description>
      </entry>
      <entry value="16" name="MAV_FRAME_RESERVED_16">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FRD" />
        <description>Retired (was a vision frame, z down).</description>
      </entry>
      <entry value="17" name="MAV_FRAME_RESERVED_17">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FLU" />
        <description>Retired (was a vision frame, z up).</description>
      </entry>
      <entry value="18" name="MAV_FRAME_RESERVED_18">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FRD" />
        <description>Retired (was an estimator frame, z down).</description>
      </entry>
      <entry value="19" name="MAV_FRAME_RESERVED_19">
        <deprecated since="2019-04" replaced_by="MAV_FRAME_LOCAL_FLU" />
        <description>Retired (was an estimator frame, z up).</description>
      </entry>
      <entry value="20" name="MAV_FRAME_LOCAL_FRD">
        <description>Earth-fixed origin; x forward (the vehicle heading, level), y right, z down.</description>
      </entry>
      <entry value="21" name="MAV_FRAME_LOCAL_FLU">
        <description>Earth-fixed origin; x forward (the vehicle heading, level), y left, z up.</description>
      </entry>
    </enum>
    <enum name="MAV_MISSION_RESULT">
      <description>Outcome of a mission transfer, in MISSION_ACK.</description>
      <entry value="0" name="MAV_MISSION_ACCEPTED">
        <description>Accepted.</description>
      </entry>
      <entry value="1" name="MAV_MISSION_ERROR">
        <description>Refused for an unspecified reason.</description>
      </entry>
      <entry value="2" name="MAV_MISSION_UNSUPPORTED_FRAME">
        <description>An item uses a frame the vehicle lacks.</description>
      </entry>
      <entry value="3" name="MAV_MISSION_UNSUPPORTED">
        <description>An item uses a command the vehicle lacks.</description>
      </entry>
      <entry value="4" name="MAV_MISSION_NO_SPACE">
        <description>Too many items for the vehicle.</description>
      </entry>
      <entry value="5" name="MAV_MISSION_INVALID">
        <description>An item has a bad parameter.</description>
      </entry>
      <entry value="6" name="MAV_MISSION_INVALID_PARAM1" />
      <entry value="7" name="MAV_MISSION_INVALID_PARAM2" />
      <entry value="8" name="MAV_MISSION_INVALID_PARAM3" />
      <entry value="9" name="MAV_MISSION_INVALID_PARAM4" />
      <entry value="10" name="MAV_MISSION_INVALID_PARAM5_X" />
      <entry value="11" name="MAV_MISSION_INVALID_PARAM6_Y" />
      <entry value="12" name="MAV_MISSION_INVALID_PARAM7" />
      <entry value="13" name="MAV_MISSION_INVALID_SEQUENCE">
        <description>An item arrived with an unexpected sequence number.</description>
      </entry>
      <entry value="14" name="MAV_MISSION_DENIED">
        <description>The vehicle takes no missions from this sender.</description>
      </entry>
      <entry value="15" name="MAV_MISSION_OPERATION_CANCELLED">
        <description>The transfer was cancelled.</description>
      </entry>
    </enum>
    <enum name="MAV_MISSION_TYPE">
      <description>Which of the vehicle's item lists a mission message is about.</description>
      <entry value="0" name="MAV_MISSION_TYPE_MISSION">
        <description>The mission proper.</description>
      </entry>
      <entry value="1" name="MAV_MISSION_TYPE_FENCE">
        <description>Geofence items.</description>
      </entry>
      <entry value="2" name="MAV_MISSION_TYPE_RALLY">
        <description>Rally (alternative return) points.</description>
      </entry>
      <entry value="255" name="MAV_MISSION_TYPE_ALL">
        <description>Every list (MISSION_CLEAR_ALL only).</description>
      </entry>
    </enum>
    <enum name="MAV_MODE_FLAG" bitmask="true">
      <description>Bits of HEARTBEAT.base_mode.</description>
      <entry value="128" name="MAV_MODE_FLAG_SAFETY_ARMED">
        <description>Armed: motors may run. Reports state only; arm with MAV_CMD_COMPONENT_ARM_DISARM.</description>
      </entry>
      <entry value="64" name="MAV_MODE_FLAG_MANUAL_INPUT_ENABLED">
        <description>Manual (RC or joystick) input accepted.</description>
      </entry>
      <entry value="32" name="MAV_MODE_FLAG_HIL_ENABLED">
        <description>Simulated (HIL); actuators held still.</description>
      </entry>
      <entry value="16" name="MAV_MODE_FLAG_STABILIZE_ENABLED">
        <description>Attitude is stabilised by the autopilot.</description>
      </entry>
      <entry value="8" name="MAV_MODE_FLAG_GUIDED_ENABLED">
        <description>Guided: follows given points or mission items.</description>
      </entry>
      <entry value="4" name="MAV_MODE_FLAG_AUTO_ENABLED">
        <description>Autonomous: the vehicle picks its own targets.</description>
      </entry>
      <entry value="2" name="MAV_MODE_FLAG_TEST_ENABLED">
        <description>Test mode, for temporary use.</description>
      </entry>
      <entry value="1" name="MAV_MODE_FLAG_CUSTOM_MODE_ENABLED">
        <description>HEARTBEAT.custom_mode holds the autopilot's own mode.</description>
      </entry>
    </enum>
    <enum name="MAV_RESULT">
      <description>Outcome of a command, in COMMAND_ACK.</description>
      <entry value="0" name="MAV_RESULT_ACCEPTED">
        <description>Done.</description>
      </entry>
      <entry value="1" name="MAV_RESULT_TEMPORARILY_REJECTED">
        <description>Valid but not possible now; may work if retried later.</description>
      </entry>
      <entry value="2" name="MAV_RESULT_DENIED">
        <description>Known command with a parameter the receiver will not take; retrying will not help.</description>
      </entry>
      <entry value="3" name="MAV_RESULT_UNSUPPORTED">
        <description>Unknown command.</description>
      </entry>
      <entry value="4" name="MAV_RESULT_FAILED">
        <description>Valid, but it failed; something must change before a retry.</description>
      </entry>
      <entry value="5" name="MAV_RESULT_IN_PROGRESS">
        <description>Running; more COMMAND_ACKs with progress follow, then a final result.</description>
      </entry>
      <entry value="7" name="MAV_RESULT_COMMAND_LONG_ONLY">
        <description>Send it as COMMAND_LONG.</description>
      </entry>
      <entry value="8" name="MAV_RESULT_COMMAND_INT_ONLY">
        <description>Send it as COMMAND_INT.</description>
      </entry>
    </enum>
    <enum name="MAV_SEVERITY">
      <description>Urgency of a STATUSTEXT, in the order of the syslog levels (RFC 5424).</description>
      <entry value="0" name="MAV_SEVERITY_EMERGENCY">
        <description>The system cannot work.</description>
      </entry>
      <entry value="1" name="MAV_SEVERITY_ALERT">
        <description>Needs action now.</description>
      </entry>
      <entry value="2" name="MAV_SEVERITY_CRITICAL">
        <description>A primary system failed.</description>
      </entry>
      <entry value="3" name="MAV_SEVERITY_ERROR">
        <description>A secondary or redundant system failed.</description>
      </entry>
      <entry value="4" name="MAV_SEVERITY_WARNING">
        <description>Will become an error if nothing is done.</description>
      </entry>
      <entry value="5" name="MAV_SEVERITY_NOTICE">
        <description>Unusual but not an error.</description>
      </entry>
      <entry value="6" name="MAV_SEVERITY_INFO">
        <description>Normal operation.</description>
      </entry>
      <entry value="7" name="MAV_SEVERITY_DEBUG">
        <description>For debugging.</description>
      </entry>
    </enum>
    <enum name="MAV_STATE">
      <entry value="0" name="MAV_STATE_UNINIT">
        <description>State not known yet.</description>
      </entry>
      <entry value="1" name="MAV_STATE_BOOT">
        <description>Starting up.</description>
      </entry>
      <entry value="2" name="MAV_STATE_CALIBRATING">
        <description>Calibrating; not ready.</description>
      </entry>
      <entry value="3" name="MAV_STATE_STANDBY">
        <description>Ready, not under way.</description>
      </entry>
      <entry value="4" name="MAV_STATE_ACTIVE">
        <description>Under way; motors may run.</description>
      </entry>
      <entry value="5" name="MAV_STATE_CRITICAL">
        <description>In a failsafe mode, still navigating.</description>
      </entry>
      <entry value="6" name="MAV_STATE_EMERGENCY">
        <description>In a failsafe mode, control lost.</description>
      </entry>
      <entry value="7" name="MAV_STATE_POWEROFF">
        <description>Shutting down.</description>
      </entry>
      <entry value="8" name="MAV_STATE_FLIGHT_TERMINATION">
        <description>Ending its operation (failsafe or commanded).</description>
      </entry>
    </enum>
    <enum name="MAV_SYS_STATUS_SENSOR" bitmask="true">
      <description>Bits of the SYS_STATUS sensor fields.</description>
      <entry value="1" name="MAV_SYS_STATUS_SENSOR_3D_GYRO" />
      <entry value="2" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL" />
      <entry value="4" name="MAV_SYS_STATUS_SENSOR_3D_MAG" />
      <entry value="8" name="MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE" />
      <entry value="16" name="MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE" />
      <entry value="32" name="MAV_SYS_STATUS_SENSOR_GPS" />
      <entry value="64" name="MAV_SYS_STATUS_SENSOR_OPTICAL_FLOW" />
      <entry value="128" name="MAV_SYS_STATUS_SENSOR_VISION_POSITION">
        <description>Position from a camera.</description>
      </entry>
      <entry value="256" name="MAV_SYS_STATUS_SENSOR_LASER_POSITION">
        <description>Position from a laser.</description>
      </entry>
      <entry value="512" name="MAV_SYS_STATUS_SENSOR_EXTERNAL_GROUND_TRUTH">
        <description>Position from an external reference system.</description>
      </entry>
      <entry value="1024" name="MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL">
        <description>Rate controller.</description>
      </entry>
      <entry value="2048" name="MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION">
        <description>Attitude controller.</description>
      </entry>
      <entry value="4096" name="MAV_SYS_STATUS_SENSOR_YAW_POSITION">
        <description>Heading controller.</description>
      </entry>
      <entry value="8192" name="MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL">
        <description>Depth/altitude controller.</description>
      </entry>
      <entry value="16384" name="MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL">
        <description>Horizontal position controller.</description>
      </entry>
      <entry value="32768" name="MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS">
        <description>Motor outputs.</description>
      </entry>
      <entry value="65536" name="MAV_SYS_STATUS_SENSOR_RC_RECEIVER" />
      <entry value="131072" name="MAV_SYS_STATUS_SENSOR_3D_GYRO2" />
      <entry value="262144" name="MAV_SYS_STATUS_SENSOR_3D_ACCEL2" />
      <entry value="524288" name="MAV_SYS_STATUS_SENSOR_3D_MAG2" />
      <entry value="1048576" name="MAV_SYS_STATUS_GEOFENCE" />
      <entry value="2097152" name="MAV_SYS_STATUS_AHRS">
        <description>Attitude and heading estimator.</description>
      </entry>
      <entry value="4194304" name="MAV_SYS_STATUS_TERRAIN">
        <description>Terrain data.</description>
      </entry>
      <entry value="8388608" name="MAV_SYS_STATUS_REVERSE_MOTOR">
        <description>Motors run reversed.</description>
      </entry>
      <entry value="16777216" name="MAV_SYS_STATUS_LOGGING" />
      <entry value="33554432" name="MAV_SYS_STATUS_SENSOR_BATTERY" />
      <entry value="67108864" name="MAV_SYS_STATUS_SENSOR_PROXIMITY" />
      <entry value="134217728" name="MAV_SYS_STATUS_SENSOR_SATCOM">
        <description>Satellite link.</description>
      </entry>
      <entry value="268435456" name="MAV_SYS_STATUS_PREARM_CHECK">
        <description>Pre-arm checks (healthy while armed).</description>
      </entry>
      <entry value="536870912" name="MAV_SYS_STATUS_OBSTACLE_AVOIDANCE" />
      <entry value="1073741824" name="MAV_SYS_STATUS_SENSOR_PROPULSION">
        <description>Propulsion: motors, speed controllers, propellers.</description>
      </entry>
      <entry value="2147483648" name="MAV_SYS_STATUS_EXTENSION_USED">
        <description>The *_extended fields carry more bits (set in the present field only).</description>
      </entry>
    </enum>
    <enum name="MAV_SYS_STATUS_SENSOR_EXTENDED" bitmask="true">
      <description>Bits of the SYS_STATUS *_extended sensor fields.</description>
      <entry value="1" name="MAV_SYS_STATUS_RECOVERY_SYSTEM">
        <description>Recovery device (parachute, float, retract).</description>
      </entry>
      <entry value="2" name="MAV_SYS_STATUS_SENSOR_LEAK">
        <description>Leak detector.</description>
      </entry>
    </enum>
    <enum name="MAV_TYPE">
      <description>Kind of vehicle or component, in HEARTBEAT: an autopilot gives its vehicle's kind, other components their own.</description>
      <entry value="0" name="MAV_TYPE_GENERIC">
        <description>Unspecified vehicle.</description>
      </entry>
      <entry value="1" name="MAV_TYPE_FIXED_WING">
        <description>Aeroplane.</description>
      </entry>
      <entry value="2" name="MAV_TYPE_QUADROTOR" />
      <entry value="3" name="MAV_TYPE_COAXIAL" />
      <entry value="4" name="MAV_TYPE_HELICOPTER">
        <description>Helicopter with a tail rotor.</description>
      </entry>
      <entry value="5" name="MAV_TYPE_ANTENNA_TRACKER">
        <description>Antenna tracker on the ground.</description>
      </entry>
      <entry value="6" name="MAV_TYPE_GCS">
        <description>Operator station.</description>
      </entry>
      <entry value="7" name="MAV_TYPE_AIRSHIP">
        <description>Powered airship.</description>
      </entry>
      <entry value="8" name="MAV_TYPE_FREE_BALLOON">
        <description>Balloon without propulsion.</description>
      </entry>
      <entry value="9" name="MAV_TYPE_ROCKET" />
      <entry value="10" name="MAV_TYPE_GROUND_ROVER" />
      <entry value="11" name="MAV_TYPE_SURFACE_BOAT">
        <description>Surface vessel.</description>
      </entry>
      <entry value="12" name="MAV_TYPE_SUBMARINE" />
      <entry value="13" name="MAV_TYPE_HEXAROTOR" />
      <entry value="14" name="MAV_TYPE_OCTOROTOR" />
      <entry value="15" name="MAV_TYPE_TRICOPTER" />
      <entry value="16" name="MAV_TYPE_FLAPPING_WING" />
      <entry value="17" name="MAV_TYPE_KITE" />
      <entry value="18" name="MAV_TYPE_ONBOARD_CONTROLLER">
        <description>Companion computer (what bathyplan reports).</description>
      </entry>
      <entry value="19" name="MAV_TYPE_VTOL_DUOROTOR">
        <description>Tail-sitter VTOL with two rotors.</description>
      </entry>
      <entry value="20" name="MAV_TYPE_VTOL_QUADROTOR">
        <description>Tail-sitter VTOL with four rotors.</description>
      </entry>
      <entry value="21" name="MAV_TYPE_VTOL_TILTROTOR" />
      
      <entry value="22" name="MAV_TYPE_VTOL_RESERVED2" />
      <entry value="23" name="MAV_TYPE_VTOL_RESERVED3" />
      <entry value="24" name="MAV_TYPE_VTOL_RESERVED4" />
      <entry value="25" name="MAV_TYPE_VTOL_RESERVED5" />
      <entry value="26" name="MAV_TYPE_GIMBAL" />
      <entry value="27" name="MAV_TYPE_ADSB">
        <description>ADS-B transceiver.</description>
      </entry>
      <entry value="28" name="MAV_TYPE_PARAFOIL">
        <description>Steerable parachute wing.</description>
      </entry>
      <entry value="29" name="MAV_TYPE_DODECAROTOR" />
      <entry value="30" name="MAV_TYPE_CAMERA" />
      <entry value="31" name="MAV_TYPE_CHARGING_STATION" />
      <entry value="32" name="MAV_TYPE_FLARM">
        <description>FLARM traffic transceiver.</description>
      </entry>
      <entry value="33" name="MAV_TYPE_SERVO" />
      <entry value="34" name="MAV_TYPE_ODID">
        <description>Open Drone ID transmitter.</description>
      </entry>
      <entry value="35" name="MAV_TYPE_DECAROTOR" />
      <entry value="36" name="MAV_TYPE_BATTERY" />
      <entry value="37" name="MAV_TYPE_PARACHUTE" />
      <entry value="38" name="MAV_TYPE_LOG" />
      <entry value="39" name="MAV_TYPE_OSD" />
      <entry value="40" name="MAV_TYPE_IMU" />
      <entry value="41" name="MAV_TYPE_GPS" />
      <entry value="42" name="MAV_TYPE_WINCH" />
      <entry value="43" name="MAV_TYPE_GENERIC_MULTIROTOR">
        <description>Multirotor of another or unknown layout.</description>
      </entry>
      <entry value="44" name="MAV_TYPE_ILLUMINATOR">
        <description>Light for lighting the surroundings.</description>
      </entry>
      <entry value="45" name="MAV_TYPE_SPACECRAFT_ORBITER">
        <description>Spacecraft in orbit.</description>
      </entry>
      <entry value="46" name="MAV_TYPE_GROUND_QUADRUPED">
        <description>Four-legged walking robot.</description>
      </entry>
      <entry value="47" name="MAV_TYPE_VTOL_GYRODYNE">
        <description>VTOL with a lifting rotor and separate thrust.</description>
      </entry>
      <entry value="48" name="MAV_TYPE_GRIPPER" />
    </enum>
    <enum name="MISSION_STATE">
      <description>Where the vehicle is in its mission, whatever its mode.</description>
      <entry value="0" name="MISSION_STATE_UNKNOWN">
        <description>The vehicle does not report it.</description>
      </entry>
      <entry value="1" name="MISSION_STATE_NO_MISSION">
        <description>No mission loaded.</description>
      </entry>
      <entry value="2" name="MISSION_STATE_NOT_STARTED">
        <description>Loaded, not yet started.</description>
      </entry>
      <entry value="3" name="MISSION_STATE_ACTIVE">
        <description>Running, or would run in an auto mode.</description>
      </entry>
      <entry value="4" name="MISSION_STATE_PAUSED">
        <description>Paused.</description>
      </entry>
      <entry value="5" name="MISSION_STATE_COMPLETE">
        <description>Every item done.</description>
      </entry>
    </enum>
    <!-- bathyplan's own definitions: planner status and operator approval of a plan. -->
    <enum name="BATHYPLAN_STATE">
      <description>What the onboard planner is doing.</description>
      <entry value="0" name="BATHYPLAN_STATE_IDLE"><description>Started, no survey running.</description></entry>
      <entry value="1" name="BATHYPLAN_STATE_MAPPING"><description>Building the depth map from what the vehicle saw.</description></entry>
      <entry value="2" name="BATHYPLAN_STATE_PLANNING"><description>Choosing the next dives.</description></entry>
      <entry value="3" name="BATHYPLAN_STATE_AWAITING_APPROVAL"><description>A plan was proposed and waits for the operator.</description></entry>
      <entry value="4" name="BATHYPLAN_STATE_UPLOADING"><description>Uploading the mission to the autopilot.</description></entry>
      <entry value="5" name="BATHYPLAN_STATE_DIVING"><description>The vehicle flies the mission.</description></entry>
      <entry value="6" name="BATHYPLAN_STATE_SURFACED"><description>At the surface between dives (GPS fix, re-plan).</description></entry>
      <entry value="7" name="BATHYPLAN_STATE_DONE"><description>Dive budget spent, survey finished.</description></entry>
      <entry value="8" name="BATHYPLAN_STATE_FAULT"><description>Stopped on an error (see STATUSTEXT).</description></entry>
    </enum>
    <enum name="BATHYPLAN_PLAN_DECISION">
      <description>The operator's answer to a proposed plan.</description>
      <entry value="1" name="BATHYPLAN_PLAN_APPROVE"><description>Fly the plan.</description></entry>
      <entry value="2" name="BATHYPLAN_PLAN_REJECT"><description>Do not fly it; the planner keeps the vehicle at the surface.</description></entry>
    </enum>
  </enums>
  <messages>
    <message id="0" name="HEARTBEAT">
      <description>Sent by every component about once a second: it is alive, what it is and its mode.</description>
      <field type="uint8_t" name="type" enum="MAV_TYPE">Kind of vehicle (from an autopilot) or of component.</field>
      <field type="uint8_t" name="autopilot" enum="MAV_AUTOPILOT">Autopilot software (MAV_AUTOPILOT_INVALID if not an autopilot).</field>
      <field type="uint8_t" name="base_mode" enum="MAV_MODE_FLAG">Mode bits.</field>
      <field type="uint32_t" name="custom_mode">Autopilot-specific mode.</field>
      <field type="uint8_t" name="system_status" enum="MAV_STATE">Overall state.</field>
      <field type="uint8_t_mavlink_version" name="mavlink_version">Protocol version; filled in by the encoder.</field>
    </message>
    <message id="1" name="SYS_STATUS">
      <description>Health of sensors and subsystems, battery and link counters.</description>
      <field type="uint32_t" name="onboard_control_sensors_present" enum="MAV_SYS_STATUS_SENSOR" print_format="0x%04x">Bit set: fitted.</field>
      <field type="uint32_t" name="onboard_control_sensors_enabled" enum="MAV_SYS_STATUS_SENSOR" print_format="0x%04x">Bit set: in use.</field>
      <field type="uint32_t" name="onboard_control_sensors_health" enum="MAV_SYS_STATUS_SENSOR" print_format="0x%04x">Bit set: working; clear: faulty.</field>
      <field type="uint16_t" name="load" units="d%">Main-loop load (1000 is full).</field>
      <field type="uint16_t" name="voltage_battery" units="mV" invalid="UINT16_MAX">Battery voltage.</field>
      <field type="int16_t" name="current_battery" units="cA" invalid="-1">Battery current.</field>
      <field type="int8_t" name="battery_remaining" units="%" invalid="-1">Charge left.</field>
      <field type="uint16_t" name="drop_rate_comm" units="c%">Share of received packets lost to corruption.</field>
      <field type="uint16_t" name="errors_comm">Received packets lost to corruption.</field>
      <field type="uint16_t" name="errors_count1">Autopilot-specific error count.</field>
      <field type="uint16_t" name="errors_count2">Autopilot-specific error count.</field>
      <field type="uint16_t" name="errors_count3">Autopilot-specific error count.</field>
      <field type="uint16_t" name="errors_count4">Autopilot-specific error count.</field>
      <extensions />
      <field type="uint32_t" name="onboard_control_sensors_present_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" print_format="0x%04x">Bit set: fitted.</field>
      <field type="uint32_t" name="onboard_control_sensors_enabled_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" print_format="0x%04x">Bit set: in use.</field>
      <field type="uint32_t" name="onboard_control_sensors_health_extended" enum="MAV_SYS_STATUS_SENSOR_EXTENDED" print_format="0x%04x">Bit set: working; clear: faulty.</field>
    </message>
    <message id="24" name="GPS_RAW_INT">
      <description>Fix straight from the GNSS receiver (not the fused estimate, see GLOBAL_POSITION_INT).</description>
      <field type="uint64_t" name="time_usec" units="us">Time, since the UNIX epoch or since boot (told apart by size).</field>
      <field type="uint8_t" name="fix_type" enum="GPS_FIX_TYPE"></field>
      <field type="int32_t" name="lat" units="degE7">Latitude, WGS84.</field>
      <field type="int32_t" name="lon" units="degE7">Longitude, WGS84.</field>
      <field type="int32_t" name="alt" units="mm">Altitude above mean sea level, up positive.</field>
      <field type="uint16_t" name="eph" invalid="UINT16_MAX" multiplier="1E-2">Horizontal dilution of precision, times 100.</field>
      <field type="uint16_t" name="epv" invalid="UINT16_MAX" multiplier="1E-2">Vertical dilution of precision, times 100.</field>
      <field type="uint16_t" name="vel" units="cm/s" invalid="UINT16_MAX">Speed over ground.</field>
      <field type="uint16_t" name="cog" units="cdeg" invalid="UINT16_MAX">Course over ground (direction of travel, not heading).</field>
      <field type="uint8_t" name="satellites_visible" invalid="UINT8_MAX">Satellites in view.</field>
      <extensions />
      <field type="int32_t" name="alt_ellipsoid" units="mm">Altitude above the WGS84 ellipsoid, up positive.</field>
      <field type="uint32_t" name="h_acc" units="mm">Horizontal position accuracy.</field>
      <field type="uint32_t" name="v_acc" units="mm">Vertical position accuracy.</field>
      <field type="uint32_t" name="vel_acc" units="mm/s">Speed accuracy.</field>
      <field type="uint32_t" name="hdg_acc" units="degE5">Heading accuracy.</field>
      <field type="uint16_t" name="yaw" units="cdeg" invalid="0">Heading from the receiver, 36000 for north (0: not provided).</field>
    </message>
    <message id="33" name="GLOBAL_POSITION_INT">
      <description>Position and velocity estimate of the autopilot, in scaled integers.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Time since boot.</field>
      <field type="int32_t" name="lat" units="degE7">Estimated latitude.</field>
      <field type="int32_t" name="lon" units="degE7">Estimated longitude.</field>
      <field type="int32_t" name="alt" units="mm">Altitude above mean sea level (negative under water).</field>
      <field type="int32_t" name="relative_alt" units="mm">Height over the home position.</field>
      <field type="int16_t" name="vx" units="cm/s">Velocity north.</field>
      <field type="int16_t" name="vy" units="cm/s">Velocity east.</field>
      <field type="int16_t" name="vz" units="cm/s">Velocity down.</field>
      <field type="uint16_t" name="hdg" units="cdeg" invalid="UINT16_MAX">Heading.</field>
    </message>
    <message id="39" name="MISSION_ITEM">
      <deprecated since="2020-06" replaced_by="MISSION_ITEM_INT" />
      <description>A mission item with float coordinates; replaced by MISSION_ITEM_INT.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="seq">Position of the item in the list, from 0.</field>
      <field type="uint8_t" name="frame" enum="MAV_FRAME">Frame of x, y, z.</field>
      <field type="uint16_t" name="command" enum="MAV_CMD">What the item does.</field>
      <field type="uint8_t" name="current">1 if this is the current item.</field>
      <field type="uint8_t" name="autocontinue">1 to go on to the next item when done, 0 to stop there.</field>
      <field type="float" name="param1">Command parameter 1 (see MAV_CMD).</field>
      <field type="float" name="param2">Command parameter 2 (see MAV_CMD).</field>
      <field type="float" name="param3">Command parameter 3 (see MAV_CMD).</field>
      <field type="float" name="param4">Command parameter 4 (see MAV_CMD).</field>
      <field type="float" name="x">Param 5: latitude or local x.</field>
      <field type="float" name="y">Param 6: longitude or local y.</field>
      <field type="float" name="z">Param 7: altitude or local z, per the frame.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="40" name="MISSION_REQUEST">
      <deprecated since="2020-06" replaced_by="MISSION_REQUEST_INT">Answer it with MISSION_ITEM_INT, as for MISSION_REQUEST_INT.</deprecated>
      <description>Asks for one mission item (legacy form; autopilots still send it).</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="seq">Item wanted.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="41" name="MISSION_SET_CURRENT">
      <superseded since="2022-08" replaced_by="MAV_CMD_DO_SET_MISSION_CURRENT" />
      <description>Make a mission item the current one (older form of MAV_CMD_DO_SET_MISSION_CURRENT).</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="seq">Item to make current.</field>
    </message>
    <message id="42" name="MISSION_CURRENT">
      <description>The item the vehicle works on, streamed and sent after a change of current item.</description>
      <field type="uint16_t" name="seq">Current item.</field>
      <extensions />
      <field type="uint16_t" name="total" invalid="UINT16_MAX">Items in the mission (0: not reported, UINT16_MAX: no mission).</field>
      <field type="uint8_t" name="mission_state" enum="MISSION_STATE" invalid="0">Mission progress.</field>
      <field type="uint8_t" name="mission_mode" invalid="0">1: the mode runs the mission, 2: it does not, 0: unknown.</field>
    </message>
    <message id="43" name="MISSION_REQUEST_LIST">
      <description>Asks for the item count, starting a download.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="44" name="MISSION_COUNT">
      <description>Number of items: starts an upload, or answers MISSION_REQUEST_LIST.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="count">Items to transfer.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="45" name="MISSION_CLEAR_ALL">
      <description>Delete every item of a list.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="46" name="MISSION_ITEM_REACHED">
      <description>The vehicle reached an item.</description>
      <field type="uint16_t" name="seq">Item reached.</field>
    </message>
    <message id="47" name="MISSION_ACK">
      <description>Ends a mission transfer, with its outcome.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint8_t" name="type" enum="MAV_MISSION_RESULT">Outcome.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="51" name="MISSION_REQUEST_INT">
      <description>Asks for one mission item, answered by MISSION_ITEM_INT.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="seq">Item wanted.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="73" name="MISSION_ITEM_INT">
      <description>A mission item with integer coordinates, as sent in an upload or download.</description>
      <field type="uint8_t" name="target_system">System the message is for.</field>
      <field type="uint8_t" name="target_component">Component the message is for.</field>
      <field type="uint16_t" name="seq">Position of the item in the list, from 0.</field>
      <field type="uint8_t" name="frame" enum="MAV_FRAME">Frame of x, y, z.</field>
      <field type="uint16_t" name="command" enum="MAV_CMD">What the item does.</field>
      <field type="uint8_t" name="current">1 if this is the current item.</field>
      <field type="uint8_t" name="autocontinue">1 to go on to the next item when done, 0 to stop there.</field>
      <field type="float" name="param1">Command parameter 1 (see MAV_CMD).</field>
      <field type="float" name="param2">Command parameter 2 (see MAV_CMD).</field>
      <field type="float" name="param3">Command parameter 3 (see MAV_CMD).</field>
      <field type="float" name="param4">Command parameter 4 (see MAV_CMD).</field>
      <field type="int32_t" name="x">Param 5: latitude times 1e7, or local x times 1e4 in metres.</field>
      <field type="int32_t" name="y">Param 6: longitude times 1e7, or local y times 1e4 in metres.</field>
      <field type="float" name="z">Param 7: altitude or local z, per the frame.</field>
      <extensions />
      <field type="uint8_t" name="mission_type" enum="MAV_MISSION_TYPE">Which item list.</field>
    </message>
    <message id="76" name="COMMAND_LONG">
      <description>A command with seven float parameters.</description>
      <field type="uint8_t" name="target_system">System to run the command.</field>
      <field type="uint8_t" name="target_component">Component to run it (0: all).</field>
      <field type="uint16_t" name="command" enum="MAV_CMD"></field>
      <field type="uint8_t" name="confirmation">0 the first time; counts up on each resend.</field>
      <field type="float" name="param1">Parameter 1 of the command.</field>
      <field type="float" name="param2">Parameter 2 of the command.</field>
      <field type="float" name="param3">Parameter 3 of the command.</field>
      <field type="float" name="param4">Parameter 4 of the command.</field>
      <field type="float" name="param5">Parameter 5 of the command.</field>
      <field type="float" name="param6">Parameter 6 of the command.</field>
      <field type="float" name="param7">Parameter 7 of the command.</field>
    </message>
    <message id="77" name="COMMAND_ACK">
      <description>Answer to a command.</description>
      <field type="uint16_t" name="command" enum="MAV_CMD">Command answered.</field>
      <field type="uint8_t" name="result" enum="MAV_RESULT">Outcome.</field>
      <extensions />
      <field type="uint8_t" name="progress">Percent done while in progress (255: unknown), or a reason for refusal.</field>
      <field type="int32_t" name="result_param2">Command-specific detail of the outcome.</field>
      <field type="uint8_t" name="target_system">System that sent the command.</field>
      <field type="uint8_t" name="target_component">Component that sent the command.</field>
    </message>
    <message id="253" name="STATUSTEXT">
      <description>A short text for the operator; long texts are split over several.</description>
      <field type="uint8_t" name="severity" enum="MAV_SEVERITY">Urgency.</field>
      <field type="char[50]" name="text">UTF-8 text, NUL-padded when shorter.</field>
      <extensions />
      <field type="uint16_t" name="id">Groups the parts of one long text (0: a text in one part).</field>
      <field type="uint8_t" name="chunk_seq">Part number, from 0; a NUL in the text marks the last part.</field>
    </message>
    <!-- bathyplan's own messages (ids 45100-45199, unused by the public dialects). -->
    <message id="45100" name="BATHYPLAN_STATUS">
      <description>Planner status, sent by the onboard computer at 1 Hz.</description>
      <field type="uint8_t" name="state" enum="BATHYPLAN_STATE">What the planner is doing.</field>
      <field type="uint32_t" name="plan_id">Id of the current plan (0: none yet).</field>
      <field type="uint16_t" name="dives_flown">Dives flown so far.</field>
      <field type="uint16_t" name="dive_budget">Dives allowed in total.</field>
      <field type="float" name="total_variance" units="m^4">Sum of map variance times cell area (NaN: no map yet).</field>
    </message>
    <message id="45101" name="BATHYPLAN_PLAN_PROPOSAL">
      <description>A plan waiting for the operator's approval; repeated until answered by BATHYPLAN_PLAN_DECISION.</description>
      <field type="uint8_t" name="target_system">System ID of the operator station (0: broadcast).</field>
      <field type="uint8_t" name="target_component">Component ID of the operator station (0: broadcast).</field>
      <field type="uint32_t" name="plan_id">Id of the proposed plan.</field>
      <field type="uint16_t" name="dives">Dives in the plan.</field>
      <field type="uint16_t" name="mission_items">Mission items the plan becomes.</field>
      <field type="float" name="length" units="m">Total transect length.</field>
      <field type="float" name="variance_before" units="m^4">Predicted total map variance before the plan.</field>
      <field type="float" name="variance_after" units="m^4">Predicted total map variance after the plan.</field>
      <field type="char[50]" name="summary">Human-readable summary, NUL-terminated if shorter than 50.</field>
    </message>
    <message id="45102" name="BATHYPLAN_PLAN_DECISION">
      <description>The operator approves or rejects a proposed plan.</description>
      <field type="uint8_t" name="target_system">System ID of the onboard computer.</field>
      <field type="uint8_t" name="target_component">Component ID of the onboard computer.</field>
      <field type="uint32_t" name="plan_id">Id of the plan decided on (must match the proposal).</field>
      <field type="uint8_t" name="decision" enum="BATHYPLAN_PLAN_DECISION">Approve or reject.</field>
    </message>
  </messages>
</mavlink>

