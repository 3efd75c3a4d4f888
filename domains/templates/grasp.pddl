; grasp: pick up and put down portable items (remotes, lids, cups, kettles).
; Included when some portable item plays a role in a functional edge.
(define (domain momagraph-grasp)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (holding ?a - agent ?x - item))
  ; pick-up (skill: grasp)
  (:action pick-up
    :parameters (?x - portable ?p - place)
    :precondition (and (at robot ?p) (located ?x ?p) (hand-free robot))
    :effect (and (holding robot ?x) (not (located ?x ?p)) (not (hand-free robot))))
  ; put-down (skill: place)
  (:action put-down
    :parameters (?x - portable ?p - place)
    :precondition (and (at robot ?p) (holding robot ?x))
    :effect (and (located ?x ?p) (hand-free robot) (not (holding robot ?x)))))
