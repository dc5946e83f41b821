<mujocoinclude model="MyoHand_v0.1.7">
<!-- =================================================
	Copyright 2020 Vikash Kumar, Vittorio Caggiano, Huawei Wang
	Model	  :: Myo Hand (MuJoCoV2.0)
	Author	:: Vikash Kumar (vikashplus@gmail.com), Vittorio Caggiano, Huawei Wang
	source	:: https://github.com/vikashplus
	License	:: Under Apache License, Version 2.0 (the "License"); you may not use this file except in compliance with the License. You may obtain a copy of the License at http://www.apache.org/licenses/LICENSE-2.0 Unless required by applicable law or agreed to in writing, software distributed under the License is distributed on an "AS IS" BASIS, WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied. See the License for the specific language governing permissions and limitations under the License.
====================================================== -->

    <body childclass="myohand" name="full_body">
      <geom name="body" type="mesh" mesh="body_norighthand" euler="0 0 3.14"/>
      <body name="thorax" pos="0 0.08 1.4" euler="1.57 -1.57 0">
        <!-- <geom name="thorax" type="mesh" mesh="thorax"/> -->
        <body name="clavicle" pos="0.006325 0.00693 0.025465">
          <!-- <geom mesh="clavicle" name="clavicle" type="mesh"/> -->
          <inertial pos="-0.011096 0.0063723 0.054168" mass="0.156" fullinertia="0.00024259 0.00025526 4.442e-05 -1.898e-05 -6.994e-05 5.371e-05"/>
          <body name="clavphant" pos="-0.01433 0.02007 0.135535">
            <body name="scapula" pos="0 0 0">
              <!-- <geom mesh="scapula" name="scapula" type="mesh"/> -->
              <inertial pos="-0.054694 -0.035032 -0.043734" mass="0.70396" fullinertia="0.0012429 0.0011504 0.0013651 0.0004494 0.00040922 0.0002411"/>
              <body name="scapphant" pos="-0.00955 -0.034 0.009">
                <inertial pos="0 0 0" mass="0.0001" fullinertia="1 1 1 0 0 0"/>
                <body name="humphant" pos="0 0 0">
                  <inertial pos="0 0 0" mass="0.0001" fullinertia="1 1 1 0 0 0"/>
                  <body name="humphant1" pos="0 0 0" euler="0 0 1.57">
                    <inertial pos="0 0 0" mass="0.0001" fullinertia="1 1 1 0 0 0"/>
                    <body name="humerus" pos="0 0 0">
                      <geom mesh="humerus" name="humerus" type="mesh"/>
                      <geom name="Elbow_PT_ECRL_wrap" type="sphere" size="0.027" pos="-0.005 -0.3 0.005" class="wrap"></geom>
                      <geom name="Elbow_PT_FCU_wrap" type="sphere" size="0.015" pos="-0.005 -0.29 -0.033" class="wrap"></geom>
                      <site name="Elbow_PT_ECRL_site_ECRL_side" pos="0.03 -0.2872 0.04"/>
                      <site name="Elbow_PT_FCU_site_FCU_side" pos="0.03 -0.2872 -0.04"/>
                      <inertial pos="0.018064 -0.140141 -0.012746" mass="1.99757" fullinertia="0.0122776 0.00255133 0.0125789 -0.00034741 -0.0002325 0.0012293"/>
                      <site name="ECRL-P1" pos="-0.0073 -0.2609 0.0091"/>
                      <site name="ECRB-P1" pos="0.0135 -0.2905 0.017"/>
                      <site name="ECU-P1" pos="0.0008 -0.2895 0.0188"/>
                      <site name="FCR-P1" pos="0.0076 -0.2781 -0.037"/>
                      <site name="FCU-P1" pos="0.0022 -0.2774 -0.0388"/>
                      <site name="PL-P1" pos="0.0046 -0.2752 -0.0386"/>
                      <site name="PT-P1" pos="0.0036 -0.2759 -0.0365"/>
                      <site name="FDS5-P1" pos="0.0042 -0.276 -0.0386"/>
                      <site name="FDS4-P1" pos="0.0048 -0.2788 -0.0373"/>
                      <site name="EDC5-P1" pos="-0.0004 -0.2883 0.0187"/>
                      <site name="EDC4-P1" pos="-0.0016 -0.2894 0.0178"/>
                      <site name="EDC3-P1" pos="0.0005 -0.2898 0.0195"/>
                      <site name="EDC2-P1" pos="0.0006 -0.289 0.0187"/>
                      <site name="EDM-P1" pos="0.0009 -0.2892 0.0185"/>
                      <body name="ulna" pos="0.0061 -0.2904 -0.0123">
                        <geom class="skin" size="0.015" fromto="-.02 0 .005 .005 -0.2 0.04"/>
                        <geom mesh="ulna" name="ulna" type="mesh"/>
                        <inertial pos="0.00971783 -0.0959509 0.024286" mass="1.1053" fullinertia="0.00541309 0.00115318 0.00494361 0.00031686 -7.615e-05 0.00109169"/>
                        <geom name="PQ2_wrap" pos="-0.0012 -0.2092 0.0428" quat="0.540178 0.481989 -0.422693 0.545183" class="wrap" size="0.007 0.005" type="cylinder"/>
                        <site name="ECU-P2" pos="-0.0139 -0.032 0.0295"/>
                        <site name="ECU-P3" pos="-0.017 -0.0543 0.0287"/>
                        <site name="ECU-P4" pos="-0.0179 -0.0957 0.0328"/>
                        <site name="PT-P2" pos="0.0085 -0.0337 -0.0143"/>
                        <site name="PT-P3" pos="0.0122 -0.0652 -0.0022"/>
                        <site name="PQ-P2" pos="0.0019 -0.2097 0.0363"/>
                        <site name="FDS3-P1" pos="-0.0067 -0.0271 -0.0019"/>
                        <site name="FDS2-P1" pos="-0.0068 -0.0282 -0.0014"/>
                        <site name="FDP5-P1" pos="-0.0063 -0.0321 0.0025"/>
                        <site name="FDP4-P1" pos="-0.005 -0.0337 0.0027"/>
                        <site name="FDP3-P1" pos="-0.0052 -0.0333 0.0021"/>
                        <site name="FDP2-P1" pos="-0.0065 -0.0318 0.0028"/>
                        <site name="EDM-P2" pos="-0.0098 -0.0391 0.0308"/>
                        <site name="EDM-P3" pos="-0.0076 -0.0827 0.0365"/>
                        <site name="EIP-P1" pos="-0.0039 -0.1665 0.0368"/>
                        <site name="EIP-P2" pos="0.0017 -0.1747 0.0405"/>
                        <site name="EPL-P1" pos="-0.0141 -0.0971 0.0295"/>
                        <site name="PQ2_site_PQ_side" pos="-0.0012 -0.2092 0.0428"/>
                        <body name="radius" pos="0.0004 -0.011503 0.019999">

                          <camera name="hand_top" pos="0.02 -0.2 0.55" euler="0 0 0"/>
                          <camera name="hand_bottom" pos="0.02 -0.2 -0.55" euler="0 3.14 0"/>
                          <camera name="hand_side_inter" pos="0.5 -0.3 0" euler="1.57 1.57 0"/>
                          <camera name="hand_side_exter" pos="-0.5 -0.3 0" euler="1.57 -1.57 0"/>

                          <joint axis="-0.017161 0.992666 -0.119668" name="pro_sup" pos="0 0 0" range="-1.5708 1.5708" damping="0.5"/>
                          <geom class="skin" size="0.02" fromto="0.015 0 -.005 0.025 -0.24 0.025"/>
                          <geom class="skin" size="0.02" fromto="-.01 0 -.010 0.015 -0.24 0.025"/>
                          <geom mesh="radius" name="radius" type="mesh"/>
                          <inertial pos="0.0336341 -0.181559 0.0156" mass="0.23359" fullinertia="0.00043855 8.859e-05 0.00040258 3.014e-05 -4.24e-06 6.418e-05"/>
                          <geom name="SUP_wrap" pos="0.0045 -0.0437 0.0059" quat="0.348354 0.118086 0.653837 -0.661213" class="wrap" size="0.008 0.02" type="cylinder"/>
                          <geom name="PQ1_wrap" pos="0.0281 -0.1986 0.0288" quat="0.15975 -0.156797 -0.702725 -0.675331" class="wrap" size="0.01 0.005" type="cylinder"/>
                          <geom name="ECU_torus_wrap" pos="-0.0163 -0.2417 0.0349" quat="0.868975 -0.476593 -0.0126204 0.132601" class="wrap" size="0.003"/>
                          <site name="ECRL-P2" pos="0.032 -0.1346 0.0278"/>
                          <site name="ECRL-P3" pos="0.0424 -0.2368 0.0362"/>
                          <site name="ECRB-P2" pos="0.029 -0.1309 0.0238"/>
                          <site name="ECRB-P3" pos="0.0355 -0.228 0.0394"/>
                          <site name="ECU-P5" pos="-0.0142 -0.227 0.0348"/>
                          <site name="FCR-P2" pos="0.0211 -0.2194 0.0013"/>
                          <site name="FCU-P3" pos="0.0108 -0.2233 0.0097"/>
                          <!-- <site name="FCU-P2" pos="0.0101 -0.1835 0.002"/> -->
                          <site name="FCU-P2" pos="0.0095 -0.1841 0.0005"></site>
                          <site name="PL-P2" pos="0.0253 -0.2392 -0.0028"/>
                          <site name="PT-P5" pos="0.0254 -0.1088 0.0198"/>
                          <site name="PT-P4" pos="0.0236 -0.0934 0.0094"/>
                          <site name="PQ-P1" pos="0.0324 -0.2 0.0196"/>
                          <site name="FDS5-P2" pos="0.0138 -0.1872 0.002"/>
                          <site name="FDS4-P2" pos="0.0157 -0.1867 0.0027"/>
                          <site name="FDS3-P2" pos="0.019 -0.1871 0.0042"/>
                          <site name="FDS2-P2" pos="0.0214 -0.1862 0.0055"/>
                          <site name="FDP5-P2" pos="0.0141 -0.1852 0.0086"/>
                          <site name="FDP4-P2" pos="0.0158 -0.1863 0.008"/>
                          <site name="FDP3-P2" pos="0.0191 -0.1864 0.0078"/>
                          <site name="FDP2-P2" pos="0.0208 -0.1856 0.0092"/>
                          <site name="EDC5-P3" pos="0.0099 -0.223 0.0362"/>
                          <site name="EDC5-P2" pos="0.0013 -0.0383 0.013"/>
                          <site name="EDC4-P3" pos="0.0088 -0.2237 0.0428"/>
                          <site name="EDC4-P2" pos="0.0026 -0.0393 0.0144"/>
                          <site name="EDC3-P3" pos="0.0144 -0.2232 0.0422"/>
                          <site name="EDC3-P2" pos="0.0032 -0.0389 0.0142"/>
                          <site name="EDC2-P3" pos="0.0153 -0.2231 0.042"/>
                          <site name="EDC2-P2" pos="0.0023 -0.0386 0.0137"/>
                          <site name="EDM-P4" pos="0.0045 -0.2264 0.0368"/>
                          <site name="EIP-P3" pos="0.0108 -0.2278 0.0366"/>
                          <site name="EPL-P2" pos="0.0012 -0.1367 0.0227"/>
                          <site name="EPL-P3" pos="0.027 -0.2187 0.0383"/>
                          <site name="EPL-P4" pos="0.0338 -0.2275 0.0461"/>
                          <site name="EPL-P5" pos="0.0423 -0.2377 0.0417"/>
                          <site name="EPB-P1" pos="0.0192 -0.147 0.0211"/>
                          <site name="EPB-P2" pos="0.0228 -0.1586 0.0266"/>
                          <site name="EPB-P3" pos="0.0383 -0.1972 0.0383"/>
                          <site name="EPB-P4" pos="0.0524 -0.2361 0.027"/>
                          <site name="FPL-P1" pos="0.0097 -0.0946 0.0177"/>
                          <site name="FPL-P2" pos="0.0166 -0.1352 0.0192"/>
                          <site name="FPL-P3" pos="0.0187 -0.1793 0.0199"/>
                          <site name="FPL-P4" pos="0.038 -0.2317 0.0158"/>
                          <site name="APL-P1" pos="0.0115 -0.0948 0.0168"/>
                          <site name="APL-P2" pos="0.0303 -0.1397 0.0351"/>
                          <site name="APL-P3" pos="0.0399 -0.1607 0.034"/>
                          <site name="APL-P4" pos="0.044 -0.1784 0.0313"/>
                          <site name="APL-P5" pos="0.055 -0.2308 0.0237"/>
                          <site name="ECU_torus_site_ECU_side" pos="-0.0163 -0.2417 0.0349"/>
                          <body name="lunate" pos="0.018 -0.242 0.025">
                            <joint axis="0 0 1" name="deviation" pos="0 0 0" range="-0.174533 0.436332" damping="0.25"/>
                            <joint axis="1 0 0" name="flexion" pos="0 0 0" range="-0.785398 0.785398" damping="0.25"/>
                            <geom mesh="lunate" name="lunate" type="mesh"/>
                            <geom name="WristExtensor_wrap" pos="0.0007 0 0.003" quat="0.807649 -0.0333177 0.588355 0.0207694" class="wrap" size="0.008 0.02" type="cylinder"/>
                            <geom name="WristFlexor_wrap" pos="0 -0.01 -0.004" quat="0.807649 -0.0333177 0.588355 0.0207694" class="wrap" size="0.007 0.02" type="cylinder"/>
                            <geom name="ExtensorEllipse_ellipsoid_wrap" pos="-0.00145969 -0.0120017 -0.00892632" quat="0.977473 -0.106567 0.15459 0.0963907" class="wrap" size="0.0237409"/>
                            <!-- <geom name="PL_ellipsoid_wrap" pos="0.0170362 -0.0128706 0.0101738" quat="0.998158 -0.0141897 0.050277 0.0308429" class="wrap" size="0.0272385"/> -->
                            <geom name="FDS_ellipsoid_wrap" type="cylinder" size="0.013 0.025" pos="0.0012 -0.0057 -0.0003" euler="0.00837758 1.48 -0.0171042" class="wrap"/>
                            <geom name="FDP_ellipsoid_wrap" type="cylinder" size="0.013 0.025" pos="-0.0022 -0.0069 0.0032" euler="-1.46747 1.37 0.121824" class="wrap"/>
                            <geom name="EDM_ellipsoid_wrap" type="cylinder" size="0.014 0.018" pos="-0.0167 -0.0022 0.0048" euler="2.9627 1.73 0.117984" class="wrap"/>
                            <geom name="FPL_ellipsoid_wrap" type="sphere" size="0.015" pos="0.02 -0.025 -0.0033" class="wrap"/>
                            <geom name="ECRL_torus_wrap" pos="0.0222 -0.0096 0.0208" quat="0.637339 0.675155 -0.168467 0.331034" class="wrap" size="0.008"/>
                            <geom name="ECRB_torus_wrap" pos="0.0126 -0.0095 0.0186" quat="0.78744 0.610837 -0.011177 -0.0818018" class="wrap" size="0.002"/>
                            <geom name="FCR_torus_wrap" pos="0.0032 -0.0045 -0.019" quat="0.71204 -0.696183 -0.0894345 0.0181554" class="wrap" size="0.0015"/>

                            <geom name="EDCL_torus_wrap" pos="-0.0128 -0.0133 0.0148" quat="0.386237 0.907673 0.159784 0.037683" class="wrap" size="0.004"/>
                            <geom name="EDCR_torus_wrap" pos="-0.0098 -0.0137 0.0166" quat="0.516906 0.814718 -0.18962 0.1819" class="wrap" size="0.003"/>
                            <geom name="EDCM_torus_wrap" pos="-0.0007 -0.0117 0.0191" quat="0.516192 0.831214 -0.100219 0.180516" class="wrap" size="0.0035"/>
                            <geom name="EDCI_torus_wrap" pos="0.009 -0.0149 0.0211" quat="0.660055 0.749868 0.0267535 0.0361877" class="wrap" size="0.0035"/>
                            <site name="ExtensorEllipse_ellipsoid_site_EIP_side" pos="-0.0195105 -0.00430577 0.0636576"/>
                            <site name="PL_ellipsoid_site_PL_side" pos="-0.0286005 -0.023546 -0.0168168"/>

                            <site name="FDS_ellipsoid_site_FDS5_side" pos="-0.00481002 -0.034454 -0.0213554"/>
                            <site name="FDS_ellipsoid_site_FDS4_side" pos="-0.00481002 -0.034454 -0.0213554" />
                            <site name="FDS_ellipsoid_site_FDS3_side" pos="-0.00481002 -0.034454 -0.0213554" />
                            <site name="FDS_ellipsoid_site_FDS2_side" pos="-0.00481002 -0.034454 -0.0213554" />

                            <site name="FDP_ellipsoid_site_FDP5_side" pos="-0.00481002 -0.034454 -0.0213554"/>
                            <site name="FDP_ellipsoid_site_FDP4_side" pos="-0.00481002 -0.034454 -0.0213554"/>
                            <site name="FDP_ellipsoid_site_FDP3_side" pos="-0.00481002 -0.034454 -0.0213554"/>
                            <site name="FDP_ellipsoid_site_FDP2_side" pos="-0.00481002 -0.034454 -0.0213554"/>
                            <site name="EDM_ellipsoid_site_EDM_side" pos="-0.0167 0.0022 0.015"/>
                            <site name="FPL_ellipsoid_site_FPL_side" pos="0.017 -0.025 -0.0033"/>
                            <site name="ECRL_torus_site_ECRL_side" pos="0.0222 -0.0096 0.0208"/>
                            <site name="ECRB_torus_site_ECRB_side" pos="0.0126 -0.0095 0.0186"/>
                            <site name="FCR_torus_site_FCR_side" pos="0.0032 -0.0045 -0.019"/>

                            <site name="EDCL_torus_site_EDC5_side" pos="-0.0128 -0.0133 0.0148"/>
                            <site name="EDCR_torus_site_EDC4_side" pos="-0.0098 -0.0137 0.0166"/>
                            <site name="EDCM_torus_site_EDC3_side" pos="-0.0007 -0.0117 0.0191"/>
                            <site name="EDCI_torus_site_EDC2_side" pos="0.009 -0.0149 0.0211"/>
                            <body name="scaphoid" pos="0.012345 -0.004464 -0.001254">
                              <geom mesh="scaphoid" name="scaphoid" type="mesh"/>
                              <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                            </body>
                            <body name="pisiform" pos="-0.013388 -0.009886 -0.010593">
                              <geom mesh="pisiform" name="pisiform" type="mesh"/>
                              <geom name="FCU_wrap" pos="0 0 0.006" quat="0.600794 -0.4144 0.573042 -0.372748" class="wrap" size="0.005 0.01" type="cylinder"/>
                              <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                              <site name="FCU-P4" pos="0.001 0.003 -0.01"/>
                            </body>
                            <body name="triquetrum" pos="-0.010784 -0.007499 -0.001289">
                              <geom mesh="triquetrum" name="triquetrum" type="mesh"/>
                              <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                            </body>
                            <body name="capitate" pos="0.003992 -0.015054 0.002327">
                              <geom mesh="capitate" name="capitate" type="mesh"/>
                              <site name="PL-P3" pos="0.0092 -0.019 -0.0175"/>
                              <site name="FDS5-P3" pos="-0.0024 -0.0139 -0.0138"/>
                              <site name="FDS4-P3" pos="-0.0008 -0.0134 -0.0136"/>
                              <site name="FDS3-P3" pos="0.0068 -0.0138 -0.014"/>
                              <site name="FDS2-P3" pos="0.0089 -0.0137 -0.0139"/>
                              <site name="FDP5-P3" pos="-0.0009 -0.0103 -0.0119"/>
                              <site name="FDP4-P3" pos="0.0011 -0.0118 -0.0118"/>
                              <site name="FDP3-P3" pos="0.0034 -0.0128 -0.0114"/>
                              <site name="FDP2-P3" pos="0.009 -0.0117 -0.0121"/>
                              <site name="EPL-P6" pos="0.0243 0.0001 0.0061"/>
                              <site name="EPB-P5" pos="0.0312 0.0026 -0.0033"/>
                              <!-- <site name="FPL-P5" pos="0.0179 0.0064 -0.0168"/> -->
                              <site name="FPL-P5" pos="0.0187 0.0088 -0.0155"></site>
                              <body name="trapezium" pos="0.015293 -0.004569 -0.010308">
                                <geom mesh="trapezium" name="trapezium" type="mesh"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                <geom name="Trpzm_wrap" pos="0.002 -0.003 0" quat="0.708942 0.660448 0.181023 0.16864" class="wrap" size="0.011"/>
                                <site name="EPL-P7" pos="0.0081 -0.0046 0.0099"/>
                                <site name="OP-P1" pos="-0.011 -0.005 -0.004"/>
                                <site name="Trpzm_site_FPL_side" pos="0.0125474 -0.0222585 0.00136571"/>
                                <site name="Trpzm_site_OP_side" pos="0.0125474 -0.0222585 0.00136571"/>
                                <site name="S_grasp" pos="-0.011 -0.06 -0.03" size=".01" group="3"/>
                                <camera name="plam_lookat" pos="-0.011 -0.06 -0.5" euler="0 3.14 0"/>

                                <!-- ======= target site 1 ======= -->
                                <site name="target1_site" type="sphere" size="0.007" rgba="1 .8 .31 1" group="3" pos="-.03 -.05 -.02"/>

                                <!-- ======= target site 2 ======= -->
                                <site name="target2_site" type="sphere" size="0.007" rgba=".84 .59 .53 1" group="3" pos=".005 -.1 -.02"/>

                                <!-- THUMB FINGER -->
                                <body name="firstmc" pos="0.0072 -0.0054 -0.0025">
                                  <joint axis="-0.042399 -0.665286 0.745384" name="cmc_abduction" pos="0 0 0" range="-0.5 0.78"/>
                                  <joint axis="0.495557 0.731736 0.467959"  name="cmc_flexion" pos="0 0 0" range="-0.78 0.7"/>
                                  <geom name="1mcskin" class="skin" size="0.0095" fromto="-.002 0.004 0.003 0.0165 -0.0292 -0.0127"/>
                                  <geom mesh="1mc" name="1mc" type="mesh"/>
                                  <geom name="MPthumb_wrap" type="cylinder" size="0.0085 0.01" pos="0.0177 -0.0305 -0.0143" euler="0.32131512 0.11013028 -0.83479098" class="wrap"/>
                                  <inertial pos="0.0078 -0.0147 -0.006" mass="0.016" fullinertia="1.2e-06 7.1e-07 1.3e-06 4.7e-07 2.5e-07 -4.1e-07"/>
                                  <site name="EPL-P8" pos="0.0066 -0.0043 0.0079"/>
                                  <site name="EPL-P9" pos="0.0216 -0.0242 -0.0053"/>
                                  <site name="EPB-P6" pos="0.0144 -0.0034 -0.004"/>
                                  <site name="EPB-P7" pos="0.0217 -0.023 -0.0114"/>
                                  <!-- <site name="FPL-P7" pos="0.001 -0.013 -0.011"/>
                                  <site name="FPL-P8" pos="0.008 -0.025 -0.012"/>
                                  <site name="APL-P6" pos="0 0.006 -0.01"/>
                                  <site name="APL-P7" pos="0.0063 0.0032 -0.0059"/>
                                  <site name="APL-P8" pos="0.014 -0.019 -0.014"/> -->
                                  <site name="FPL-P7" pos="-0.0061 -0.0162 -0.0094"></site>
                                  <site name="FPL-P8" pos="0.0021 -0.023 -0.0096"></site>
                                  <site name="APL-P6" pos="0 0.006 -0.01"></site>
                                  <site name="APL-P7" pos="0.0063 0.0032 -0.0059"></site>
                                  <site name="APL-P8" pos="0.0083 -0.0059 -0.006"></site>
                                  <site name="OP-P2" pos="0.011 -0.03 -0.016"/>
                                  <!-- <site name="MPthumb_site_EPL_side" pos="0.0233473 -0.0173314 -0.02" /> -->
                                  <site name="MPthumb_site_EPB_side" pos="0.0252901 -0.0179637 -0.00935966" />
                                  <site name="MPthumb_site_FPL_side" pos="0.0177 -0.0305 -0.0143"/>
                                  <body name="proximal_thumb" pos="0.0165 -0.0292 -0.0127">
                                    <joint axis="-0.084295 -0.203488 0.975442" name="mp_flexion" pos="0 0 0" range="-0.785398 0.698132"/>
                                    <geom class="skin" size="0.0085" fromto="0 0 0 0.014 -0.0259 -0.0101"/>
                                    <geom mesh="thumbprox" name="thumbprox" type="mesh"/>
                                    <geom name="IPthumb_wrap" type="cylinder" size="0.00450000 0.005" pos="0.0121 -0.0302 -0.0096" euler="0.30473449 0.01291544 0.08796459" class="wrap"/>
                                    <inertial pos="0.0096 -0.0163 -0.0063" mass="0.0079" fullinertia="2.6e-07 7.1e-07 2.9e-07 1e-07 4e-08 -6e-08"/>
                                    <site name="EPL-P10" pos="0.0115 -0.0036 0.0016"/>
                                    <site name="EPL-P11" pos="0.0192 -0.0265 -0.0104"/>
                                    <site name="EPB-P8" pos="0.0093 -0.0062 -0.0056"/>
                                    <!-- <site name="FPL-P9" pos="-0.005 -0.006 -0.002"/> -->
                                    <site name="FPL-P9" pos="-0.0045 -0.0184 -0.0051"></site>
                                    <site name="FPL-P10" pos="0.0059 -0.026 -0.0111"/>
                                    <site name="IPthumb_site_EPL_side" pos="0.0167862 -0.030399 -0.0079041"/>
                                    <site name="IPthumb_site_FPL_side" pos="0.00820158 -0.028993 -0.00586527"/>
                                    <body name="distal_thumb" pos="0.014 -0.0259 -0.0101">
                                      <geom class="skin" size="0.0065" fromto="0 0 0 0.010 -0.018 -0.007"/>
                                      <joint axis="-0.050102 -0.479623 0.876043" name="ip_flexion" pos="0 0 0" range="-1.309 0.436332"/>
                                      <geom mesh="thumbdist" name="thumbdist" type="mesh"/>
                                      <inertial pos="0.0056 -0.0104 -0.0044" mass="0.003" fullinertia="5e-08 3e-08 5e-08 1e-08 1e-08 -1e-08"/>
                                      <site name="EPL-P12" pos="0.0054 -0.0071 -0.0046"/>
                                      <site name="FPL-P11" pos="0.0024 -0.0113 -0.0041"/>
                                      <geom class="skin" type="ellipsoid" size=".007 .0055 .002" pos=".015 -.018 -.007" euler="0.2 1.57 1.5" rgba="1 1 1 .8"/>
                                      <site name="THtip" size="0.005" pos=".010 -.020 -.008" rgba=".8 0 0 1"/>
                                    </body>
                                  </body>
                                </body>
                              </body>
                              <body name="trapezoid" pos="0.009143 -0.004062 -0.002464">
                                <geom mesh="trapezoid" name="trapezoid" type="mesh"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                              </body>
                              <body name="hamate" pos="-0.010969 -0.002495 -0.00075">
                                <geom mesh="hamate" name="hamate" type="mesh"/>
                                <geom name="APL_torus_wrap" pos="0.0082 0.0023 -0.0101" quat="0.686412 -0.716478 0.0748666 -0.0994649" class="wrap" size="0.004"/>
                                <site name="APL_torus_site_APL_side" pos="0.0082 0.0023 -0.0101"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                              </body>
                              <body name="secondmc" pos="0.014685 -0.03762 0.005032">
                                <geom name="2mcskin" class="skin" size="0.010 0.028" euler="1.42 0.15 -.1"/>
                                <geom mesh="2mc" name="2mc" type="mesh"/>
                                <geom name="2ndmcp_ellipsoid_wrap" type="cylinder" size="0.0065 0.005" pos="0.0058 -0.0294 0.0007" euler="0.84927721 -1.33552594 1.33814394" class="wrap"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                <!-- <site name="ECRL-P4" pos="0.0025 0.0164 0.0008"/>
                                <site name="FCR-P3" pos="-0.0034 0.0192 -0.0092"/>
                                <site name="FDS2-P4" pos="-0.003 0.001 -0.008"/>
                                <site name="FDS2-P5" pos="0.001 -0.023 -0.004"/>
                                <site name="FDP2-P4" pos="-0.004 0.007 -0.002"/>
                                <site name="FDP2-P5" pos="0.0028 -0.0215 -0.004"/>
                                <site name="EDC2-P4" pos="0.003 -0.0282 0.015"/>
                                <site name="EIP-P4" pos="-0.0108 0.0153 0.0068"/>
                                <site name="EIP-P5" pos="0.0044 -0.026 0.0128"/>
                                <site name="RI2-P1" pos="-0.0041 -0.0002 -0.0048"/>
                                <site name="RI2-P2" pos="0.0091 -0.02 -0.0049"/>
                                <site name="LU_RB2-P1" pos="-0.0041 -0.0002 -0.0048"/>
                                <site name="LU_RB2-P2" pos="0.0102 -0.0265 0"/>
                                <site name="UI_UB2-P1" pos="-0.0041 -0.0002 -0.0048"/>
                                <site name="UI_UB2-P2" pos="-0.0033 -0.0294 -0.0001"/> -->
                                <site name="ECRL-P4" pos="0.0025 0.0164 0.0008"></site>
                                <site name="FCR-P3" pos="-0.0034 0.0192 -0.0092"></site>
                                <site name="FDS2-P4" pos="-0.0041 -0.0002 -0.0048"></site>
                                <site name="FDS2-P5" pos="0.0049 -0.0138 -0.0007"></site>
                                <site name="FDP2-P4" pos="-0.0043 0.0066 -0.0025"></site>
                                <site name="FDP2-P5" pos="0.0041 -0.016 -0.0042"></site>
                                <site name="EDC2-P4" pos="0.0031 -0.0295 0.0124"></site>
                                <site name="EIP-P4" pos="-0.0108 0.0153 0.0068"></site>
                                <site name="EIP-P5" pos="0.0044 -0.026 0.0128"></site>
                                <site name="RI2-P1" pos="-0.0041 -0.0002 -0.0048"></site>
                                <site name="RI2-P2" pos="0.0091 -0.02 -0.0049"></site>
                                <site name="LU_RB2-P1" pos="-0.0041 -0.0002 -0.0048"></site>
                                <site name="LU_RB2-P2" pos="0.0102 -0.0265 -0"></site>
                                <site name="UI_UB2-P1" pos="-0.0041 -0.0002 -0.0048"></site>
                                <site name="UI_UB2-P2" pos="-0.0033 -0.0294 -0.0001"></site>
                                <site name="2ndmcp_ellipsoid_site_FDS2_side" pos="0 0 0"/>
                                <site name="2ndmcp_ellipsoid_site_FDP2_side" pos="0.0058 -0.0294 -0.0087"/>
                                <site name="2ndmcp_ellipsoid_site_EDC2_side" pos="0.0058 -0.0294 0.0087"/>
                                <site name="2ndmcp_ellipsoid_site_EIP_side" pos="0.0058 -0.0294 0.0087"/>
                                <site name="2ndmcp_ellipsoid_site_RI2_side" pos="-0.0107522 -0.0332733 0.00473501"/>
                                <body name="proxph2" pos="0.003501 -0.028243 0.00362">
                                  <joint axis="0.995013 0.09975 0" name="mcp2_flexion" pos="0 0 0" range="0 1.5708"/>
                                  <joint axis="-0.054999 0.085899 0.994785"  name="mcp2_abduction" pos="0 0 0" range="-0.261799 0.261799"/>
                                  <geom class="skin" size="0.009 0.020" pos="0.004 -0.0210 0.00362" euler="1.45 0.15 -.35"/>
                                  <geom mesh="2proxph" name="2proxph" type="mesh"/>
                                  <geom name="Secondpm_wrap" type="cylinder" size="0.0042 0.005" pos="0.0075 -0.0407 0.0061" euler="0.74193947 -1.47393055 0.70965087" class="wrap"/>
                                  <inertial pos="0 0 0" mass="0.01" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                  <!-- <site name="FDS2-P6" pos="0.001 -0.001 -0.009"/>
                                  <site name="FDS2-P7" pos="0.0064 -0.0368 0.0023"/>
                                  <site name="FDP2-P6" pos="0.001 -0.0134 -0.0095"/>
                                  <site name="FDP2-P7" pos="0.008 -0.0363 0.0026"/>
                                  <site name="EDC2-P5" pos="-0.0003 -0.0108 0.0116"/>
                                  <site name="EDC2-P6" pos="0.006 -0.041 0.013"/>
                                  <site name="EIP-P6" pos="0.0017 -0.0103 0.0095"/>
                                  <site name="EIP-P7" pos="0.0071 -0.0413 0.0141"/>
                                  <site name="RI2-P3" pos="0.007 -0.0067 -0.0001"/>
                                  <site name="LU_RB2-P3" pos="0.0084 -0.0083 0"/>
                                  <site name="LU_RB2-P4" pos="0.013 -0.042 0.007"/>
                                  <site name="UI_UB2-P3" pos="-0.005 -0.013 0.004"/>
                                  <site name="UI_UB2-P4" pos="0.002 -0.045 0.011"/> -->
                                  <site name="FDS2-P6" pos="0.0013 -0.0084 -0.012"></site>
                                  <site name="FDS2-P7" pos="0.0064 -0.0368 0.0023"></site>
                                  <site name="FDP2-P6" pos="0.0033 -0.0202 -0.005"></site>
                                  <site name="FDP2-P7" pos="0.0063 -0.0343 -0.0006"></site>
                                  <site name="EDC2-P5" pos="0.002 -0.01 0.007"></site>
                                  <site name="EDC2-P6" pos="0.007 -0.038 0.012"></site>
                                  <site name="EIP-P6" pos="0.0017 -0.0103 0.0095"></site>
                                  <site name="EIP-P7" pos="0.0071 -0.0413 0.0141"></site>
                                  <site name="RI2-P3" pos="0.007 -0.0067 -0.0001"></site>
                                  <site name="LU_RB2-P3" pos="0.0084 -0.0083 -0"></site>
                                  <site name="LU_RB2-P4" pos="0.0113 -0.0339 0.0094"></site>
                                  <site name="UI_UB2-P3" pos="-0.0043 -0.0159 0.0024"></site>
                                  <site name="UI_UB2-P4" pos="0.001 -0.0394 0.0111"></site>
                                  <site name="Secondpm_site_EDC2_side" pos="0.0075 -0.0407 0.0121"/>
                                  <site name="Secondpm_site_EIP_side" pos="0.00869283 -0.0401863 0.0131834"/>
                                  <site name="Secondpm_site_LU_RB2_side" pos="0.075 -0.0507 0.01"/>
                                  <site name="Secondpm_site_UI_UB2_side" pos="0.0147187 -0.0418367 0.0110691"/>
                                  <body name="midph2" pos="0.00751 -0.041273 0.007326">
                                    <geom class="skin" size="0.008 0.012" pos="0.0013 -0.012 0.00" euler="1.5 0.14 -.35"/>
                                    <joint axis="0.97517 0.0998334 -0.197677" name="pm2_flexion" pos="0 0 0" range="0 1.5708"/>
                                    <geom mesh="2midph" name="2midph" type="mesh"/>
                                    <geom name="Secondmd_wrap" pos="0.0036 -0.0243 0.0003" quat="0.749819 -0.0209733 -0.656264 0.0815428" class="wrap" size="0.003 0.005" type="cylinder"/>
                                    <inertial pos="0 0 0" mass="0.003" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                    <!-- <site name="FDS2-P8" pos="0.0013 -0.019 -0.0034"/>
                                    <site name="FDP2-P8" pos="0.0007 -0.0089 -0.0077"/>
                                    <site name="FDP2-P9" pos="0.001 -0.017 -0.005"/>
                                    <site name="EDC2-P7" pos="-0.0009 -0.0046 0.0074"/>
                                    <site name="EDC2-P8" pos="0.003 -0.0249 0.0048"/>-->
                                    <site name="EIP-P8" pos="0.0012 -0.009 0.006"/>
                                    <site name="EIP-P9" pos="0.004 -0.026 0.004"/>
                                    <!-- <site name="LU_RB2-P5" pos="0.006 -0.008 0.001"/>
                                    <site name="LU_RB2-P6" pos="0.006 -0.021 0.002"/>
                                    <site name="UI_UB2-P5" pos="-0.003 -0.01 0.004"/>
                                    <site name="UI_UB2-P6" pos="0.001 -0.023 0.003"/> -->
                                    <site name="FDS2-P8" pos="-0.0002 -0.0088 -0.0041"></site>
                                    <site name="FDP2-P8" pos="0.0006 -0.0088 -0.0058"></site>
                                    <site name="FDP2-P9" pos="0.0043 -0.0196 -0.0035"></site>
                                    <!-- <site name="EDC2-P7" pos="0.001 -0.009 0.0035"></site>
                                    <site name="EDC2-P8" pos="0.003 -0.025 0.0035"></site> -->
                                    <site name="EDC2-P7" pos="-0.0009 -0.0046 0.0074"/>
                                    <site name="EDC2-P8" pos="0.003 -0.0249 0.0048"/>
                                    <site name="LU_RB2-P5" pos="0.006 -0.008 0.001"></site>
                                    <site name="LU_RB2-P6" pos="0.006 -0.021 0.002"></site>
                                    <site name="UI_UB2-P5" pos="-0.0041 -0.0066 0.0038"></site>
                                    <site name="UI_UB2-P6" pos="0.001 -0.023 0.003"></site>
                                    <site name="Secondmd_site_EDC2_side" pos="0.00435202 -0.0234011 0.00618443"/>
                                    <site name="Secondmd_site_EIP_side" pos="0.00435202 -0.0234011 0.00618443"/>
                                    <body name="distph2" pos="0.003333 -0.024888 0.00122">
                                      <joint axis="0.995004 0.0998334 0" name="md2_flexion" pos="0 0 0" range="0 1.5708"/>
                                      <geom class="skin" size="0.007 0.008" pos="0.001 -0.008 0.00" euler="1.5 0.14 -.35"/>
                                      <geom mesh="2distph" name="2distph" type="mesh"/>
                                      <inertial pos="0 0 0" mass="0.002" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                      <site name="FDP2-P10" pos="0.0007 -0.0056 -0.004"/>
                                      <site name="EDC2-P9" pos="0 -0.0056 0.0034"/>
                                      <site name="EIP-P10" pos="0.001 -0.004 0.003"/>
                                      <site name="EIP-P11" pos="0.0026 -0.0123 0.0027"/>
                                      <geom class="skin" type="ellipsoid" size=".005 .008 .002" pos=".003 -.018 0.0055" euler="0.2 0.1 0.15" rgba="1 1 1 .8"/>
                                      <site name="IFtip" size="0.005" pos=".002 -.018 -.00" rgba="0 0.8 0 1"/>
                                    </body>
                                  </body>
                                </body>
                              </body>
                              <!-- MIDDLE FINGER -->
                              <body name="thirdmc" pos="0.000477 -0.039239 0.007377">
                                <geom name="3mcskin" class="skin" size="0.010 0.028" euler="1.42 0.01 0" pos="0 0 0"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                <geom mesh="3mc" name="3mc" type="mesh"/>
                                <geom name="3rdmcp_ellipsoid_wrap" type="cylinder" size="0.0065 0.005" pos="0.0016 -0.0271 0.0001" euler="2.5794221 -1.44967048 2.90614774" class="wrap"/>
                                <site name="ECRB-P4" pos="0.0045 0.0279 0.0011"/>
                                <site name="PL-P4" pos="0.0018 0.0083 -0.0024"/>
                                <site name="FDS4-P4" pos="-0.0091 0.0054 -0.0108"/>
                                <site name="FDS3-P4" pos="0.0013 0.0064 -0.0095"/>
                                <site name="FDS3-P5" pos="0.0024 -0.0244 -0.0104"/>
                                <site name="FDP4-P4" pos="-0.0104 0.0047 -0.008"/>
                                <site name="FDP3-P4" pos="-0.0013 0.0061 -0.0084"/>
                                <!-- <site name="FDP3-P5" pos="0.0005 -0.019 -0.0031"/> -->
                                <site name="FDP3-P5" pos="0.0019 -0.0151 -0.0068"></site>
                                <site name="EDC3-P4" pos="-0.0007 -0.0263 0.0112"/>
                                <site name="RI3-P1" pos="0.0013 0.0064 -0.0095"/>
                                <site name="RI3-P2" pos="0.0096 -0.0027 -0.0048"/>
                                <site name="LU_RB3-P1" pos="0.0013 0.0064 -0.0095"/>
                                <!-- <site name="LU_RB3-P2" pos="0.009 -0.019 -0.005"/> -->
                                <site name="LU_RB3-P2" pos="0.0102 -0.0232 -0.0008"></site>
                                <site name="UI_UB3-P1" pos="0.0013 0.0064 -0.0095"/>
                                <!-- <site name="UI_UB3-P2" pos="-0.0077 -0.0271 -0.004"/> -->
                                <site name="UI_UB3-P2" pos="-0.0031 -0.0248 -0.0034"></site>
                                <site name="RI4-P1" pos="-0.0091 0.0054 -0.0108"/>
                                <site name="LU_RB4-P1" pos="-0.0091 0.0054 -0.0108"/>
                                <site name="UI_UB4-P1" pos="-0.0091 0.0054 -0.0108"/>
                                <site name="RI5-P1" pos="-0.0091 0.0054 -0.0108"/>
                                <site name="LU_RB5-P1" pos="-0.0091 0.0254 -0.0108"/>
                                <site name="UI_UB5-P1" pos="-0.0201 0.0254 -0.0158"/>
                                <site name="3rdmcp_ellipsoid_site_FDS3_side" pos="0.0015 -0.025 0.002"/>
                                <site name="3rdmcp_ellipsoid_site_FDP3_side" pos="0.0015 -0.025 0.002"/>
                                <site name="3rdmcp_ellipsoid_site_EDC3_side" pos="0.0016 -0.0291 0.0081"/>
                                <site name="3rdmcp_ellipsoid_site_LU_RB3_side" pos="0 0 0"/>
                                <body name="proxph3" pos="0.00024 -0.02629 0.001778">
                                  <geom class="skin" size="0.009 0.022" pos="0.001 -0.022 0.004" euler="1.5 0.045 -.35"/>
                                  <joint axis="0.980067 0 0.198669" name="mcp3_flexion" pos="0 0 0" range="0 1.5708"/>
                                  <joint axis="-0.198669 0 0.980067" name="mcp3_abduction" pos="0 0 0" range="-0.261799 0.261799"/>
                                  <geom mesh="3proxph" name="3proxph" type="mesh"/>
                                  <geom name="Thirdpm_wrap" pos="0.0017 -0.0439 0.005" quat="0.700673 0.00645453 -0.712452 0.0377825" class="wrap" size="0.004 0.005" type="cylinder"/>
                                  <inertial pos="0 0 0" mass="0.01" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                  <!-- <site name="FDS3-P6" pos="0.0009 -0.017 -0.0128"/>
                                  <site name="FDS3-P7" pos="0.001 -0.038 -0.002"/>
                                  <site name="FDP3-P6" pos="0.0006 -0.0146 -0.0088"/>
                                  <site name="FDP3-P7" pos="0.0016 -0.0389 -0.0027"/>
                                  <site name="EDC3-P5" pos="0 -0.013 0.01"/>
                                  <site name="EDC3-P6" pos="0.002 -0.043 0.013"/>
                                  <site name="RI3-P3" pos="0.0076 -0.0117 0.0005"/>
                                  <site name="LU_RB3-P3" pos="0.009 -0.004 -0.001"/>
                                  <site name="LU_RB3-P4" pos="0.009 -0.039 0.014"/>
                                  <site name="UI_UB3-P3" pos="-0.0074 -0.0117 -0.0018"/>
                                  <site name="UI_UB3-P4" pos="-0.0053 -0.0352 0.0116"/> -->
                                  <site name="FDS3-P6" pos="0.0006 -0.0146 -0.0088"></site>
                                  <site name="FDS3-P7" pos="0.0045 -0.0376 -0.0021"></site>
                                  <site name="FDP3-P6" pos="0.0007 -0.0158 -0.0081"></site>
                                  <site name="FDP3-P7" pos="0.0024 -0.0364 -0.0005"></site>
                                  <site name="EDC3-P5" pos="-0.0012 -0.0122 0.0107"></site>
                                  <site name="EDC3-P6" pos="0.0017 -0.0414 0.0113"></site>
                                  <site name="RI3-P3" pos="0.0076 -0.0117 0.0005"></site>
                                  <site name="LU_RB3-P3" pos="0.0068 -0.022 0.0073"></site>
                                  <site name="LU_RB3-P4" pos="0.0058 -0.0447 0.0076"></site>
                                  <site name="UI_UB3-P3" pos="-0.0012 -0.0183 -0.0093"></site>
                                  <site name="UI_UB3-P4" pos="-0.0043 -0.0428 0.0069"></site>                                <site name="Thirdpm_site_EDC3_side" pos="0.00155575 -0.04355 0.012991"/>
                                  <site name="Thirdpm_site_LU_RB3_side" pos="0.00155575 -0.04355 0.012991"/>
                                  <site name="Thirdpm_site_UI_UB3_side" pos="0.00155575 -0.04355 0.012991"/>
                                  <body name="midph3" pos="0.00165 -0.044211 0.00623">
                                    <joint axis="1 0 0" name="pm3_flexion" pos="0 0 0" range="0 1.5708"/>
                                    <geom class="skin" size="0.008 0.014" pos="0.0012 -0.014 0.00" euler="1.55 0.06 -.35"/>
                                    <geom mesh="3midph" name="3midph" type="mesh"/>
                                    <inertial pos="0 0 0" mass="0.002" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                    <geom name="Thirdmd_wrap" pos="0.0014 -0.0289 0.0012" quat="0.708186 -0.0221627 -0.701515 0.0765368" class="wrap" size="0.003 0.005" type="cylinder"/>
                                    <!-- <site name="FDS3-P8" pos="-0.001 -0.013 -0.006"/>
                                    <site name="FDP3-P8" pos="-0.0001 -0.0103 -0.0072"/>
                                    <site name="FDP3-P9" pos="0.0021 -0.0227 -0.0034"/>
                                    <site name="EDC3-P7" pos="0.0006 -0.0037 0.0065"/>
                                    <site name="EDC3-P8" pos="0.0011 -0.029 0.0051"/>
                                    <site name="LU_RB3-P5" pos="0.006 -0.007 0.006"/>
                                    <site name="UI_UB3-P5" pos="-0.0055 -0.0088 0.0058"/> -->
                                    <site name="FDS3-P8" pos="0.0002 -0.0107 -0.0054"></site>
                                    <site name="FDP3-P8" pos="0.0016 -0.0115 -0.0051"></site>
                                    <site name="FDP3-P9" pos="0.0021 -0.0214 -0.0021"></site>
                                    <site name="EDC3-P7" pos="0.0004 -0.0042 0.0062"></site>
                                    <site name="EDC3-P8" pos="0.0011 -0.029 0.0051"></site>
                                    <site name="LU_RB3-P5" pos="0.0049 -0.0116 0.0035"></site>
                                    <site name="UI_UB3-P5" pos="-0.0054 -0.0077 0.006"></site>
                                    <site name="Thirdmd_site_EDC3_side" pos="0.00142423 -0.028063 0.00714128"/>
                                    <body name="distph3" pos="0.001365 -0.029047 0.001954">
                                      <joint axis="1 0 0" name="md3_flexion" pos="0 0 0" range="0 1.5708"/>
                                      <geom class="skin" size="0.007 0.008" pos="0.0013 -0.009 -.002" euler="1.6 .05 0"/>
                                      <geom mesh="3distph" name="3distph" type="mesh"/>
                                    <inertial pos="0 0 0" mass="0.002" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                      <site name="FDP3-P10" pos="0.0008 -0.004 -0.002"/>
                                      <site name="EDC3-P9" pos="0.0008 -0.0058 0.0041"/>
                                      <geom class="skin" type="ellipsoid" size=".0055 .008 .002" pos="0.002 -.019 0.003" euler="0.2 0 0.0" rgba="1 1 1 .8"/>
                                      <site name="MFtip" size="0.005" pos=".002 -.019 -.001" rgba="0 0 0.8 1"/>
                                    </body>
                                  </body>
                                </body>
                              </body>

                              <!-- RING FINGER -->
                              <body name="fourthmc" pos="-0.012046 -0.040519 0.003513">
                                <geom name="4mcskin" class="skin" size="0.0095 0.026" euler="1.55 -.08 0" pos=".001 0.002 -.00"/>
                                <geom mesh="4mc" name="4mc" type="mesh"/>
                                <!-- <geom name="4thmcp_ellipsoid_wrap" pos="-0.00413111 -0.0311007 0.00480312" quat="0.562021 -0.225806 -0.785857 0.124787" class="wrap" size="0.00604155"/> -->
                                <geom name="4thmcp_ellipsoid_wrap" type="cylinder" size="0.0065 0.005" pos="-0.0003 -0.0254 -0.0003" euler="-2.97212118 -1.22173048 -2.46318317" class="wrap"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                <!-- <site name="FDS5-P4" pos="-0.0029 0.0085 -0.0121"/>
                                <site name="FDS4-P5" pos="-0.0005 -0.0104 -0.0089"/>
                                <site name="FDP5-P4" pos="-0.003 0.015 -0.013"/>
                                <site name="FDP4-P5" pos="-0.0005 -0.0105 -0.0083"/>
                                <site name="EDC4-P4" pos="-0.002 -0.022 0.009"/>
                                <site name="RI4-P2" pos="0.0079 -0.0144 -0.0003"/>
                                <site name="LU_RB4-P2" pos="0.006 -0.0054 -0.0067"/>
                                <site name="UI_UB4-P2" pos="-0.006 -0.021 -0.006"/> -->
                                <site name="FDS5-P4" pos="-0.0029 0.0085 -0.0121"></site>
                                <site name="FDS4-P5" pos="0.002 -0.0138 -0.006"></site>
                                <site name="FDP5-P4" pos="-0.0069 0.0089 -0.0062"></site>
                                <site name="FDP4-P5" pos="-0.0006 -0.0136 -0.0063"></site>
                                <site name="EDC4-P4" pos="-0.0004 -0.0207 0.0095"></site>
                                <site name="RI4-P2" pos="0.0079 -0.0144 -0.0003"></site>
                                <site name="LU_RB4-P2" pos="0.0032 -0.0224 -0.0008"></site>
                                <site name="UI_UB4-P2" pos="-0.0048 -0.0241 -0.0044"></site>
                                <site name="4thmcp_ellipsoid_site_FDS4_side" pos="-0.002 -0.024 0.002"/>
                                <site name="4thmcp_ellipsoid_site_FDP4_side" pos="-0.002 -0.024 0.002"/>
                                <site name="4thmcp_ellipsoid_site_EDC4_side" pos="-0.0003 -0.0254 0.0083"/>
                                <!-- <site name="4thmcp_ellipsoid_site_LU_RB4_side" pos="0.00421203 -0.0190492 -0.00875925"/> -->
                                <site name="4thmcp_ellipsoid_site_UI_UB4_side" pos="-0.0107758 -0.0261555 -0.00498369"/>

                                <body name="proxph4" pos="-0.00183 -0.023689 -0.000173">
                                  <joint axis="0.900447 0 0.434966"  name="mcp4_flexion" pos="0 0 0" range="0 1.5708"/>
                                  <joint axis="-0.434966 0 0.900447" name="mcp4_abduction" pos="0 0 0" range="-0.261799 0.261799"/>
                                  <geom class="skin" size="0.0085 0.018" pos="-.001 -0.0200 .0008" euler="1.57 -.08 0"/>
                                  <geom mesh="4proxph" name="4proxph" type="mesh"/>
                                  <inertial pos="0 0 0" mass="0.01" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                  <!-- <geom name="Fourthpm_wrap" pos="-0.0033 -0.0401 -0.0001" quat="0.35623 -0.660837 -0.527455 0.397727" class="wrap" size="0.004 0.005" type="cylinder"/> -->
                                  <geom name="Fourthpm_wrap" type="cylinder" size="0.00400000 0.005" pos="-0.0033 -0.0401 -0.0001" euler="-3.02291026 -1.12311937 -1.27251956" class="wrap"/>
                                  <!-- <site name="FDS4-P6" pos="0.0019 -0.02 -0.0049"/>
                                  <site name="FDS4-P7" pos="0.0011 -0.0331 -0.0063"/>
                                  <site name="FDP4-P6" pos="0.0018 -0.0199 -0.004"/>
                                  <site name="FDP4-P7" pos="-0.001 -0.034 -0.006"/>
                                  <site name="EDC4-P5" pos="-0.002 -0.013 0.01"/>
                                  <site name="EDC4-P6" pos="-0.005 -0.042 0.009"/>
                                  <site name="RI4-P3" pos="0.0031 -0.0243 0.0001"/>
                                  <site name="LU_RB4-P3" pos="0.0049 -0.0105 0.0053"/>
                                  <site name="LU_RB4-P4" pos="0.0017 -0.0304 0.0059"/>
                                  <site name="UI_UB4-P3" pos="-0.009 -0.017 0.005"/>
                                  <site name="UI_UB4-P4" pos="-0.0086 -0.0401 0.0045"/> -->
                                  <site name="FDS4-P6" pos="0.0001 -0.0127 -0.0075"></site>
                                  <site name="FDS4-P7" pos="0.0006 -0.0361 -0.001"></site>
                                  <site name="FDP4-P6" pos="-0.0012 -0.012 -0.0088"></site>
                                  <site name="FDP4-P7" pos="-0.0034 -0.0332 -0.0019"></site>
                                  <site name="EDC4-P5" pos="-0.002 -0.0084 0.0088"></site>
                                  <site name="EDC4-P6" pos="-0.0038 -0.038 0.0048"></site>
                                  <site name="RI4-P3" pos="0.0031 -0.0243 0.0001"></site>
                                  <site name="LU_RB4-P3" pos="0.0002 -0.0146 0.0006"></site>
                                  <site name="LU_RB4-P4" pos="0.0013 -0.0403 0.0041"></site>
                                  <site name="UI_UB4-P3" pos="-0.0042 -0.0212 -0.0055"></site>
                                  <site name="UI_UB4-P4" pos="-0.0089 -0.0388 0.0018"></site>
                                  <site name="Fourthpm_site_EDC4_side" pos="0.00028232 -0.0402561 0.008299"/>
                                  <!-- <site name="Fourthpm_site_LU_RB4_side" pos="-0.00228232 -0.0322561 -0.001299"/> -->
                                  <site name="Fourthpm_site_UI_UB4_side" pos="-0.0089 -0.0388 0.0018"/>
                                  <body name="midph4" pos="-0.003528 -0.040255 0.001345">
                                    <joint axis="0.921061 0 0.389418" name="pm4_flexion" pos="0 0 0" range="0 1.5708"/>
                                    <geom class="skin" size="0.0075 0.01" pos="-.00 -0.012 -.001" euler="1.58 -.08 0"/>
                                    <geom mesh="4midph" name="4midph" type="mesh"/>
                                    <geom name="Fourthmd_wrap" type="cylinder" size="0.00300000 0.005" pos="-0.0021 -0.0247 -0.0001" euler="-3.02971705 -1.10287355 -2.87211382" class="wrap"/>
                                    <inertial pos="0 0 0" mass="0.003" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                    <!-- <site name="FDS4-P8" pos="-0.0009 -0.0147 -0.0021"/>
                                    <site name="FDP4-P8" pos="0.001 -0.009 -0.007"/>
                                    <site name="FDP4-P9" pos="-0.001 -0.018 -0.003"/>
                                    <site name="EDC4-P7" pos="-0.003 -0.015 0.006"/>
                                    <site name="EDC4-P8" pos="-0.004 -0.026 0.006"/>
                                    <site name="LU_RB4-P5" pos="0.0005 -0.0149 0.0048"/>
                                    <site name="UI_UB4-P5" pos="-0.005 -0.014 0.004"/> -->
                                    <site name="FDS4-P8" pos="0 -0.0119 -0.0018"></site>
                                    <site name="FDP4-P8" pos="0.0023 -0.0071 -0.006"></site>
                                    <site name="FDP4-P9" pos="-0.0007 -0.0197 -0.0013"></site>
                                    <site name="EDC4-P7" pos="-0.0019 -0.0058 0.0088"></site>
                                    <site name="EDC4-P8" pos="-0.004 -0.026 0.006"></site>
                                    <site name="LU_RB4-P5" pos="0.0043 -0.0045 0.0043"></site>
                                    <site name="UI_UB4-P5" pos="-0.0058 -0.004 0.0034"></site>
                                    <site name="Fourthmd_site_EDC4_side" pos="-0.0021 -0.0247 0.0061" rgba="1 0 0 1"/>

                                    <body name="distph4" pos="-0.002317 -0.024789 0.000563">
                                      <joint axis="0.825336 0 0.564642" name="md4_flexion" pos="0 0 0" range="0 1.5708"/>
                                      <geom class="skin" size="0.0068 0.008" pos="0.00 -0.01 -.002" euler="1.6 -.1 0"/>
                                      <geom mesh="4distph" name="4distph" type="mesh"/>
                                      <inertial pos="0 0 0" mass="0.002" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                      <site name="FDP4-P10" pos="0.0002 -0.014 -0.0022"/>
                                      <site name="EDC4-P9" pos="-0.001 -0.008 0.003"/>
                                      <geom class="skin" type="ellipsoid" size=".005 .008 .002" pos="-.004 -.019 0.003" euler="0.2 -.5 0.0" rgba="1 1 1 .8"/>
                                      <site name="RFtip" size="0.005" pos="-.001 -.018 .001" rgba="0.8 0.8 0 1"/>
                                    </body>
                                  </body>
                                </body>
                              </body>

                              <!-- Little Finger -->
                              <body name="fifthmc" pos="-0.021896 -0.034683 -0.004218">
                                <geom name="5mcskin" class="skin" size="0.0095 0.024" euler="1.6 -.13 0" pos=".001 0.002 -.001"/>
                                <geom mesh="5mc" name="5mc" type="mesh"/>
                                <!-- <geom name="5thmcp_ellipsoid_wrap" pos="0.00188166 -0.0190329 -0.0064628" quat="0.442485 -0.205619 -0.870066 -0.070096" class="wrap" size="0.00833444"/> -->
                                <geom name="5thmcp_ellipsoid_wrap" type="cylinder" size="0.0065 0.005" pos="-0.0004 -0.0218 -0.0037" euler="-2.67175002 -0.83479098 -2.4659757" class="wrap"/>
                                <inertial pos="0 0 0" mass="0.02" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                <site name="ECU-P6" pos="-0.0006 0.0207 0.0029"/>
                                <site name="FCU-P5" pos="0.0015 0.017 -0.0033"/>
                                <site name="FDS5-P5" pos="-0.00010445     -0.01308000     -0.00952000"/>
                                <!-- <site name="FDP5-P5" pos="0.004 0 -0.004"/>
                                <site name="EDC5-P4" pos="-0.005 -0.018 0.004"/> -->
                                <site name="FDP5-P5" pos="0.001 -0.013 -0.0087"></site>
                                <site name="EDC5-P4" pos="-0.0013 -0.0182 0.0057"></site>
                                <site name="EDM-P5" pos="0.0013 0.0244 0.0079"/>
                                <site name="EDM-P6" pos="-0.0054 -0.0185 0.0032"/>
                                <!-- <site name="RI5-P2" pos="0.003 -0.0162 0.005"/>
                                <site name="LU_RB5-P2" pos="0.0034 -0.0001 -0.0009"/>
                                <site name="UI_UB5-P2" pos="-0.008 -0.019 -0.006"/> -->
                                <site name="RI5-P2" pos="0.0061 -0.0149 -0.0066"></site>
                                <site name="LU_RB5-P2" pos="0.0061 -0.0199 -0.0002"></site>
                                <site name="UI_UB5-P2" pos="-0.0051 -0.0197 -0.0076"></site>
                                <site name="5thmcp_ellipsoid_site_FDS5_side" pos="0.00787277 -0.0230374 -0.0115918"/>
                                <site name="5thmcp_ellipsoid_site_FDP5_side" pos="-0.0107453 -0.0256233 -0.000443011"/>
                                <site name="5thmcp_ellipsoid_site_EDC5_side" pos="-0.0101211 -0.0279141 -0.00430677"/>
                                <site name="5thmcp_ellipsoid_site_LU_RB5_side" pos="-0.00890322 -0.0194098 -0.0110643"/>
                                <site name="5thmcp_ellipsoid_site_UI_UB5_side" pos="0.00407413 -0.0225573 -0.0142669"/>
                                <body name="proxph5" pos="-0.001597 -0.021431 -0.001496">
                                  <joint axis="0.825336 0 0.564642"  name="mcp5_flexion" pos="0 0 0" range="0 1.5708"/>
                                  <joint axis="-0.564642 0 0.825336" name="mcp5_abduction" pos="0 0 0" range="-0.261799 0.261799"/>
                                  <geom class="skin" size="0.008 0.016" pos="-.003 -0.018 -.002" euler="1.68 -.1 0"/>
                                  <geom mesh="5proxph" name="5proxph" type="mesh"/>
                                  <geom name="Fifthpm_wrap" pos="-0.0046 -0.0349 -0.0042" quat="0.4295 -0.0398509 -0.90052 -0.0548241" class="wrap" size="0.004 0.005" type="cylinder"/>
                                  <inertial pos="0 0 0" mass="0.005" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                  <!-- <site name="FDS5-P6" pos="0.0018 -0.0143 -0.0055"/>
                                  <site name="FDS5-P7" pos="0.001 -0.021 -0.007"/>
                                  <site name="FDP5-P6" pos="-0.001 -0.018 -0.008"/>
                                  <site name="FDP5-P7" pos="-0.001 -0.026 -0.007"/>
                                  <site name="EDC5-P5" pos="-0.006 -0.018 0.004"/>
                                  <site name="EDC5-P6" pos="-0.008 -0.034 0.001"/> -->
                                  <site name="EDM-P7" pos="-0.0054 -0.0324 0.0001"/>
                                  <!-- <site name="RI5-P3" pos="0.003 -0.018 0.001"/>
                                  <site name="LU_RB5-P3" pos="0.0047 -0.01 0.0042"/>
                                  <site name="LU_RB5-P4" pos="-0.002 -0.034 0.002"/>
                                  <site name="UI_UB5-P3" pos="-0.0073 -0.0152 -0.0032"/>
                                  <site name="UI_UB5-P4" pos="-0.009 -0.034 -0.006"/> -->
                                  <site name="FDS5-P6" pos="-0.0017 -0.0149 -0.0071"></site>
                                  <site name="FDS5-P7" pos="-0.0025 -0.0259 -0.0054"></site>
                                  <site name="FDP5-P6" pos="-0.001 -0.0137 -0.0051"></site>
                                  <site name="FDP5-P7" pos="-0.0005 -0.0291 -0.008"></site>
                                  <site name="EDC5-P5" pos="-0.0045 -0.0123 0.0063"></site>
                                  <site name="EDC5-P6" pos="-0.0079 -0.0322 0.0025"></site>
                                  <site name="RI5-P3" pos="0.0047 -0.0143 0.0023"></site>
                                  <site name="LU_RB5-P3" pos="0.0035 -0.0131 0.002"></site>
                                  <site name="LU_RB5-P4" pos="-0.0032 -0.0372 0.0031"></site>
                                  <site name="UI_UB5-P3" pos="-0.0031 -0.0177 -0.0079"></site>
                                  <site name="UI_UB5-P4" pos="-0.0107 -0.0359 -0.0032"></site>

                                  <site name="Fifthpm_site_EDC5_side" pos="-0.0026 -0.0399 -0.0022"/>
                                  <site name="Fifthpm_site_LU_RB5_side" pos="-0.0032 -0.0372 0.0031"/>
                                  <site name="Fifthpm_site_UI_UB5_side" pos="-0.0107 -0.0359 -0.0032"/>

                                  <body name="midph5" pos="-0.005279 -0.035563 -0.002879">
                                  <joint axis="0.825336 0 0.564642" name="pm5_flexion" pos="0 0 0" range="0 1.5708"/>
                                    <geom class="skin" size="0.007 0.009" pos="-.001 -0.011 -.0025" euler="1.68 -.12 0"/>
                                    <geom mesh="5midph" name="5midph" type="mesh"/>
                                    <geom name="Fifthmd_wrap" pos="-0.0025 -0.0205 -0.0025" quat="0.35929 -0.0253303 -0.929016 -0.0848458" class="wrap" size="0.003 0.005" type="cylinder"/>
                                    <inertial pos="0 0 0" mass="0.002" fullinertia="0.0001 0.0001 0.0001 0 0 0"/>
                                    <site name="FDS5-P8" pos="0.0011 -0.0182 -0.0046"/>
                                    <site name="FDP5-P8" pos="-0.001 -0.009 -0.004"/>
                                    <site name="FDP5-P9" pos="-0.001 -0.016 -0.004"/>
                                    <site name="EDC5-P7" pos="-0.005 -0.01 0.002"/>
                                    <site name="EDC5-P8" pos="-0.005 -0.021 0"/>
                                    <site name="LU_RB5-P5" pos="-0.0007 -0.0167 0.0017"/>
                                    <site name="UI_UB5-P5" pos="-0.005 -0.016 -0.002"/>
                                    <site name="Fifthmd_site_EDC5_side" pos="-0.00694323 -0.0205834 0.00153122"/>
                                    <site name="EDM-P8" pos="-0.002 -0.003 0.003"/>

                                    <body name="distph5" pos="-0.002871 -0.020677 -0.002243">
                                    <joint axis="0.643112 -0.226804 0.731414" name="md5_flexion" pos="0 0 0" range="0 1.5708"/>
                                      <geom class="skin" size="0.006 0.007" pos="-.0002 -0.009 -.002" euler="1.65 -.1 0"/>
                                      <geom mesh="5distph" name="5distph" type="mesh"/>
                                      <inertial pos="0 0 0" mass="0.001" fullinertia="0.0001 0.0001 0.0001 0 0 0"></inertial>
                                      <site name="FDP5-P10" pos="-0.0003 -0.0139 -0.0048"/>
                                      <site name="EDC5-P9" pos="-0.002 -0.007 0"/>
                                      <site name="EDM-P9" pos="-0.0023 -0.0033 0.0006"/>
                                      <geom class="skin" type="ellipsoid" size=".0045 .006 .002" pos="-.005 -.018 0.000" euler="0.2 -.8 0.0" rgba="1 1 1 .8"/>
                                      <site name="LFtip" size="0.005" pos="-.001 -.017 -.003" rgba="0.8 0 0.8 1"/>
                                    </body>
                                  </body>
                                </body>
                              </body>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
</mujocoinclude>
