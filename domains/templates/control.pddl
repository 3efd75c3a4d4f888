; control: a switch, button or remote controls a device, (controls T D).
; A fixed trigger is pressed where it is, with a free hand; a remote is
; pressed while held, from a place where the device is in view (the
; device's own place, or the remote's place when the remote is in front of
; the device). A device with a power_by edge must be powered first.
(define (domain momagraph-control)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (holding ?a - agent ?x - item)
    (controls ?t - item ?d - item)
    (in-view ?d - item ?p - place)
    (powered ?d - item)
    (on ?d - item)
    (off ?d - item))
  ; switch-on (skill: press): press a switch or button
  (:action switch-on
    :parameters (?s - fixed ?d - item ?p - place)
    :precondition (and (controls ?s ?d) (located ?s ?p) (at robot ?p) (hand-free robot)
                       (powered ?d) (off ?d))
    :effect (and (on ?d) (not (off ?d))))
  ; switch-off (skill: press)
  (:action switch-off
    :parameters (?s - fixed ?d - item ?p - place)
    :precondition (and (controls ?s ?d) (located ?s ?p) (at robot ?p) (hand-free robot) (on ?d))
    :effect (and (off ?d) (not (on ?d))))
  ; remote-on (skill: press): press a held remote at the device
  (:action remote-on
    :parameters (?r - portable ?d - item ?p - place)
    :precondition (and (controls ?r ?d) (holding robot ?r) (at robot ?p) (in-view ?d ?p)
                       (powered ?d) (off ?d))
    :effect (and (on ?d) (not (off ?d))))
  ; remote-off (skill: press)
  (:action remote-off
    :parameters (?r - portable ?d - item ?p - place)
    :precondition (and (controls ?r ?d) (holding robot ?r) (at robot ?p) (in-view ?d ?p) (on ?d))
    :effect (and (off ?d) (not (on ?d)))))
