<?xml version="1.0" encoding="UTF-8"?>
<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1">
  <log uidWell="W-1" uidWellbore="W-1-ST" uid="TL-1">
    <nameWell>EXAMPLE-1</nameWell>
    <nameWellbore>EXAMPLE-1 ST</nameWellbore>
    <name>Surface time log 1 s</name>
    <serviceCompany>EDR</serviceCompany>
    <indexType>date time</indexType>
    <startDateTimeIndex>2024-03-01T12:00:00.000Z</startDateTimeIndex>
    <endDateTimeIndex>2024-03-01T12:00:03.900Z</endDateTimeIndex>
    <direction>increasing</direction>
    <indexCurve>TIME</indexCurve>
    <nullValue>-999.25</nullValue>
    <logCurveInfo uid="TIME"><mnemonic>TIME</mnemonic><unit>unitless</unit><typeLogData>date time</typeLogData></logCurveInfo>
    <logCurveInfo uid="RPM"><mnemonic>RPM</mnemonic><unit>rpm</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="TQA"><mnemonic>TQA</mnemonic><unit>kN.m</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="HKLA"><mnemonic>HKLA</mnemonic><unit>kN</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="WOBA"><mnemonic>WOBA</mnemonic><unit>kN</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="MFIA"><mnemonic>MFIA</mnemonic><unit>L/min</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="SPPA"><mnemonic>SPPA</mnemonic><unit>kPa</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logCurveInfo uid="DEPT_TVD"><mnemonic>DEPT_TVD</mnemonic><unit>m</unit><typeLogData>double</typeLogData></logCurveInfo>
    <logData>
      <mnemonicList>TIME,RPM,TQA,HKLA,WOBA,MFIA,SPPA,DEPT_TVD</mnemonicList>
      <unitList>unitless,rpm,kN.m,kN,kN,L/min,kPa,m</unitList>
      <data>2024-03-01T12:00:00.000Z,120.00,9.491,1419.9,140.1,2498,19995,2950.0</data>
      <data>2024-03-01T12:00:00.100Z,120.16,9.507,1419.8,140.2,2498,20011,2950.0</data>
      <data>2024-03-01T12:00:00.200Z,120.31,9.523,1419.7,140.3,2498,20024,2950.0</data>
      <data>2024-03-01T12:00:00.300Z,120.42,9.537,1419.6,140.4,2498,20029,2950.0</data>
      <data>2024-03-01T12:00:00.400Z,120.49,9.548,1419.6,140.4,2498,20026,2950.0</data>
      <data>2024-03-01T12:00:00.500Z,120.50,,1419.5,140.5,2498,20015,2950.0</data>
      <data>2024-03-01T12:00:00.600Z,120.45,9.558,-999.25,140.5,2498,20000,2950.0</data>
      <data>2024-03-01T12:00:00.700Z,120.36,9.557,1419.4,140.6,2498,19983,2950.0</data>
      <data>2024-03-01T12:00:00.800Z,120.23,9.552,1419.4,140.6,2498,19969,2950.0</data>
      <data>2024-03-01T12:00:00.900Z,120.07,9.543,1419.4,140.6,2498,19961,2950.0</data>
      <data>2024-03-01T12:00:01.000Z,119.90,9.531,1419.5,140.5,2498,19962,2950.0</data>
      <data>2024-03-01T12:00:01.100Z,119.75,9.517,1419.5,140.5,2498,19970,2950.0</data>
      <data>2024-03-01T12:00:01.200Z,119.62,9.500,1419.6,140.4,2498,19985,2950.0</data>
      <data>2024-03-01T12:00:01.300Z,119.54,9.483,1419.6,140.3,2498,20002,2950.0</data>
      <data>2024-03-01T12:00:01.400Z,119.50,9.467,1419.7,140.3,2498,20017,2950.0</data>
      <data>2024-03-01T12:00:01.500Z,119.52,9.452,1419.8,140.2,2498,20027,2950.0</data>
      <data>2024-03-01T12:00:01.600Z,119.59,9.439,1419.9,140.1,2498,20029,2950.0</data>
      <data>2024-03-01T12:00:01.700Z,119.71,9.430,1420.0,140.0,2498,20022,2950.0</data>
      <data>2024-03-01T12:00:01.800Z,119.86,9.424,1420.1,139.9,2498,20009,2950.0</data>
      <data>2024-03-01T12:00:01.900Z,120.03,9.423,1420.1,139.8,2498,19992,2950.0</data>
      <data>2024-03-01T12:00:02.000Z,120.19,9.426,1420.2,139.8,2498,19976,2950.0</data>
      <data>2024-03-01T12:00:02.100Z,120.33,9.432,1420.3,139.7,2498,19964,2950.0</data>
      <data>2024-03-01T12:00:02.200Z,120.43,9.443,1420.3,139.7,2498,19960,2950.0</data>
      <data>2024-03-01T12:00:02.300Z,120.49,9.456,1420.3,139.7,2498,19965,2950.0</data>
      <data>2024-03-01T12:00:02.400Z,120.49,9.472,1420.3,139.7,2498,19976,2950.0</data>
      <data>2024-03-01T12:00:02.500Z,120.44,9.488,1420.3,139.7,2498,19993,2950.0</data>
      <data>2024-03-01T12:00:02.600Z,120.34,9.505,1420.3,139.7,2498,20009,2950.0</data>
      <data>2024-03-01T12:00:02.700Z,120.21,9.521,1420.2,139.8,2498,20023,2950.0</data>
      <data>2024-03-01T12:00:02.800Z,120.05,9.535,1420.2,139.8,2498,20029,2950.0</data>
      <data>2024-03-01T12:00:02.900Z,119.88,9.547,1420.1,139.9,2498,20027,2950.0</data>
      <data>2024-03-01T12:00:03.000Z,119.73,9.554,1420.0,NaN kN,2498,20017,2950.0</data>
      <data>2024-03-01T12:00:03.100Z,119.61,9.558,1419.9,140.1,2498,20002,2950.0</data>
      <data>2024-03-01T12:00:03.200Z,119.53,9.558,1419.8,140.2,2498,19985,2950.0</data>
      <data>2024-03-01T12:00:03.300Z,119.50,9.553,1419.7,140.3,2498,19970,2950.0</data>
      <data>2024-03-01T12:00:03.400Z,119.53,9.545,1419.7,140.3,2498,19962,2950.0</data>
      <data>2024-03-01T12:00:03.500Z,119.61,9.533,1419.6,140.4,2498,19961,2950.0</data>
      <data>2024-03-01T12:00:03.600Z,119.73,9.519,1419.5,140.5,2498,19969,2950.0</data>
      <data>2024-03-01T12:00:03.700Z,119.88,9.503,1419.5,140.5,2498,19983,2950.0</data>
      <data>2024-03-01T12:00:03.800Z,120.05,9.486,1419.4,140.5,2498,20000,2950.0</data>
      <data>2024-03-01T12:00:03.900Z,120.21,9.469,1419.4,140.6,2498,20016,2950.0</data>
    </logData>
  </log>
</logs>
